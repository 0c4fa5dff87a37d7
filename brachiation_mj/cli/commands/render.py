"""``brachiation-mj render``: a saved trajectory (.npz) to a stick-diagram or realistic video."""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path
from typing import Any

from brachiation_mj.errors import ParameterError

_SIZE = re.compile(r"^\s*(\d+)\s*[xX]\s*(\d+)\s*$")


def parse_size(text: str, name: str = "--size") -> tuple[int, int]:
    """``WxH`` in pixels, e.g. ``1280x720``, each at least 1 (ParameterError naming ``name``)."""
    match = _SIZE.match(text)
    if not match:
        raise ParameterError(f"{name} must be WIDTHxHEIGHT in pixels, e.g. 1280x720, got {text!r}")
    width, height = int(match.group(1)), int(match.group(2))
    if width < 1 or height < 1:
        raise ParameterError(f"{name} must be at least 1x1 pixels, got {text!r}")
    return width, height


def _positive(name: str):
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not value > 0 or value != value or value == float("inf"):
            raise argparse.ArgumentTypeError(f"{name} must be a finite number > 0, got {text!r}")
        return value

    return parse


def add_parser(subparsers) -> None:
    """Add the ``render`` subcommand (a saved trajectory to a video) and its options to ``subparsers``
    (the action of :meth:`argparse.ArgumentParser.add_subparsers`); the parsed namespace's
    ``run`` is :func:`run`."""
    parser = subparsers.add_parser(
        "render",
        help="render a saved trajectory to MP4 or GIF (offscreen, no display needed)",
        description="Render a saved trajectory (.npz) offscreen to an MP4 (H.264) or, by the "
        "output's extension, a GIF. Stick style: the paper's Fig. 7 with fading ghosts and "
        "the hand's trail; realistic style: the model's own geoms.",
    )
    parser.add_argument(
        "--trajectory", required=True, metavar="FILE", help="trajectory .npz (from `brachiation-mj find`)"
    )
    parser.add_argument("--out", required=True, metavar="FILE", help="output video, .mp4 or .gif")
    parser.add_argument("--style", choices=("stick", "realistic"), default="stick")
    parser.add_argument(
        "--fps", type=_positive("--fps"), default=None, help="frames per second (default 60 for MP4, 50 for GIF)"
    )
    parser.add_argument(
        "--size", default="1280x720", metavar="WxH", help="image size in pixels (default 1280x720, at most 1920x1080)"
    )
    parser.add_argument(
        "--slowmo",
        type=_positive("--slowmo"),
        default=1.0,
        metavar="F",
        help="slow-motion factor: 2 plays at half speed (default 1, real time)",
    )
    parser.add_argument(
        "--overlay",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="time, joint torques and the hand's distance to the target bar",
    )
    parser.add_argument(
        "--diagram", metavar="FILE.png", default=None, help="also write the static stick diagram (Fig. 7) as a PNG"
    )
    parser.add_argument("--json", action="store_true", help="print a JSON summary, no progress")
    parser.set_defaults(run=run)


def run(args) -> int:
    """Render the trajectory ``args.trajectory`` to the video ``args.out`` (MP4 or GIF by
    extension; ``--style``, ``--size``, ``--fps``, ``--slowmo``, ``--overlay``), and with
    ``--diagram`` its stick diagram (PNG); print the frames, sizes and times (``--json``: one
    JSON object). Returns 0."""
    width, height = parse_size(args.size)
    from brachiation_mj import render  # imports brachiation_mj.gl_backend before mujoco
    from brachiation_mj.planning.trajectory import Trajectory

    options = render.VideoOptions(
        style=args.style, width=width, height=height, fps=args.fps, slowmo=args.slowmo, overlay=args.overlay
    )
    render.output_suffix(args.out)
    from brachiation_mj.atomic import check_output

    check_output(args.out, name="--out")
    if args.diagram:
        if Path(args.diagram).suffix.lower() != ".png":
            raise ParameterError(f"--diagram is a PNG: {args.diagram!r} must end in .png")
        check_output(args.diagram, name="--diagram")
    traj = Trajectory.load(args.trajectory)
    progress = None
    bars: list[Any] = []  # the tqdm bar, once made
    if not args.json:
        from tqdm import tqdm

        def progress(done: int, total: int | None, what: str) -> None:  # checks.Progress
            if not bars:  # created on the first frame, so errors before it print no bar
                bars.append(tqdm(total=total, unit="frame", desc="render", file=sys.stderr, leave=False))
            bars[0].update(done - bars[0].n)

    try:
        info = render.render_trajectory(traj, args.out, options, progress=progress)
    finally:
        for bar in bars:
            bar.close()
    diagram = None
    if args.diagram:
        diagram = render.stick_diagram(
            traj, args.diagram, render.VideoOptions(width=width, height=height, overlay=False)
        )
    summary = {
        "out": str(info.path),
        **info.summary(),
        "render_s": round(info.render_seconds, 3),
        "diagram": None if diagram is None else str(diagram),
    }
    if args.json:
        print(json.dumps(summary))
    else:
        print(
            f"wrote {info.path}: {info.frames} frames, {info.width}x{info.height} at "
            f"{info.fps:g} fps ({info.duration:.3f} s of video for {info.motion_time:.3f} s "
            f"of motion) in {info.render_seconds:.1f} s"
        )
        if diagram is not None:
            print(f"wrote {diagram}")
    return 0
