"""The default atlas from the command line (goal <= 600 s on 2 workers), beside the
wall it would take at this run's machine speed with both workers always busy.

The command is the README's: ``brachiation-mj sweep --hand 1,2 --T 0.50:0.90:0.005 --spacing
0.20:0.30:0.005 --workers 2 --out X --json`` (3,402 points, 42 lines; ``--quick``: hand 2 at
0.24 and 0.25 m, 162 points, against 600 s x 162 / 3,402), run as a user runs it, in its own
process, into a new store. The compiled solver is built (or loaded) before the clock starts.

A machine's speed may drift between runs while every run of the same code takes the same
IPOPT iterations, so the goal is met or missed by the machine as much as by the code. The
baseline says which: a reference line (hand 2 at
0.25 m, T 0.60-0.70 s by 5 ms; ``solve_line`` in this process, alone) is solved before and
after the atlas, and its mean wall per IPOPT iteration times the atlas's iterations over 2
workers is the atlas's wall at this moment's speed with no start-up and no idle worker. The
ratio (baseline / measured) is the share of that ideal the engine reached.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

#: The atlas's goal (s) on 2 workers, for the default grid.
GOAL_S: float = 600.0
#: The default atlas's axes as the README's command spells them, and the quick run's.
DEFAULT_AXES: dict[str, str] = {"hand": "1,2", "T": "0.50:0.90:0.005", "spacing": "0.20:0.30:0.005"}
QUICK_AXES: dict[str, str] = {**DEFAULT_AXES, "hand": "2", "spacing": "0.24,0.25"}


def _points(axes: dict[str, str]) -> int:
    from brachiation_mj.studies import atlas
    from brachiation_mj.studies.atlas_store import parse_range

    return atlas.make_grid(**{name: parse_range(name, text) for name, text in axes.items()}).size


def _reference_ms_per_iteration() -> tuple[float, int]:
    """(wall per IPOPT iteration in ms, iterations) of the reference line solved alone."""
    from brachiation_mj.planning.collocation import solve_line
    from brachiation_mj.studies.atlas_store import parse_range

    Ts = parse_range("T", "0.60:0.70:0.005")
    t0 = time.perf_counter()
    pts = solve_line(Ts, hand=2, spacing=0.25)
    wall = time.perf_counter() - t0
    its = sum(p.iterations for p in pts)
    return 1000.0 * wall / its, its


def run(quick: bool = False) -> list[dict]:
    from brachiation_mj.planning import collocation
    from brachiation_mj.studies.atlas_store import open_dataset

    collocation.problem(cache="auto")  # the compiled entry, on disk for the workers
    axes = QUICK_AXES if quick else DEFAULT_AXES
    grid = [arg for name, text in axes.items() for arg in (f"--{name}", text)]
    load0 = os.getloadavg()[0]
    ms_before, ref_its = _reference_ms_per_iteration()
    with tempfile.TemporaryDirectory() as tmp:
        store = f"{tmp}/atlas.zarr"
        cmd = [
            sys.executable,
            "-m",
            "brachiation_mj.cli.main",
            "sweep",
            *grid,
            "--workers",
            "2",
            "--out",
            store,
            "--json",
        ]
        t0 = time.perf_counter()
        out = subprocess.run(cmd, check=True, capture_output=True, text=True, env=dict(os.environ))
        wall = time.perf_counter() - t0
        reported = json.loads(out.stdout)
        ds = open_dataset(store)
        its = int(ds["iterations"].values.sum())
        points = int(ds["done"].values.sum())
        busy = float(np.nansum(ds["solve_time_s"].values)) / (2 * wall)
        feasible = [int(ds["feasible"].values[h].sum()) for h in range(ds.sizes["hand"])]
    ms_after, _ = _reference_ms_per_iteration()
    load1 = os.getloadavg()[0]
    ms = 0.5 * (ms_before + ms_after)
    ideal = its * ms / 1000.0 / 2
    goal = GOAL_S * points / _points(DEFAULT_AXES)
    stderr_lines = [line for line in out.stderr.splitlines() if line.strip()]
    return [
        {
            "name": f"the {'quick' if quick else 'default'} atlas, {points} points on a LocalCluster of 2 workers "
            f"(the command's own wall {reported['wall_time_s']:.1f} s; {its} IPOPT iterations, "
            f"{1000 * wall * 2 / its:.2f} ms of wall x 2 workers an iteration; workers busy {busy:.3f}; "
            f"feasible points by hand {feasible}; {len(stderr_lines)} line(s) on stderr; "
            f"reference line alone {ms_before:.2f} ms an iteration before, {ms_after:.2f} after "
            f"({ref_its} iterations); load average {load0:.1f} -> {load1:.1f})",
            "value": wall,
            "unit": "s",
            "baseline_name": "its iterations at the reference line's ms an iteration, over 2 workers",
            "baseline_value": ideal,
            "ratio": ideal / wall,
            "goal": f"<= {goal:.0f} s",
            "met": wall <= goal,
        },
    ]
