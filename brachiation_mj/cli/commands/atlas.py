"""``brachiation-mj atlas``: pictures and answers from a feasibility atlas written by ``sweep``."""

from __future__ import annotations

import argparse
import json


def add_parser(subparsers) -> None:
    """Add the ``atlas`` subcommand (the figures and answers of a feasibility atlas) and its options to
    ``subparsers``
    (the action of :meth:`argparse.ArgumentParser.add_subparsers`); the parsed namespace's
    ``run`` is :func:`run`."""
    p = subparsers.add_parser(
        "atlas",
        help="draw a feasibility atlas (T x spacing maps, gear and payload)",
        description=__doc__.splitlines()[0],
    )
    p.add_argument("store", help="the Zarr store written by brachiation-mj sweep")
    p.add_argument("--out", default="outputs/atlas", help="folder for the PNGs (default outputs/atlas)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Draw the atlas of the store ``args.store`` into the folder ``args.out`` and print, per hand,
    the window of swing times at the paper's spacing, the least-effort swing and the count of
    feasible points (``--json``: one JSON object with the figures' paths). Returns 0."""
    from brachiation_mj.atomic import check_output
    from brachiation_mj.render.atlas_figures import draw_atlas, summarize
    from brachiation_mj.studies.atlas_store import open_dataset

    ds = open_dataset(args.store)
    check_output(args.out, kind="files_in", name="--out")
    paths = draw_atlas(ds, args.out)
    summary = summarize(ds)
    summary["figures"] = [str(p) for p in paths]
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    for hand, h in summary["hands"].items():
        window = h["window_at_paper_spacing_s"]
        w = f"{window[0]:.3f}-{window[1]:.3f} s" if window else "none"
        le = (
            (
                f"T = {h['least_effort_T_s']:.3f} s at {h['least_effort_spacing_m']:.3f} m "
                f"({h['least_effort_n2m2s']:.4g} N^2 m^2 s)"
            )
            if h["least_effort_T_s"] is not None
            else "none"
        )
        print(
            f"hand {hand}: window at {summary['paper_spacing_m']:.3f} m: {w}; least effort {le}; "
            f"{h['points_feasible']} of {h['points_done']} points feasible"
        )
    for p in paths:
        print(p)
    return 0
