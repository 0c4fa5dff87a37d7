"""The atlas sweep on dask.distributed: the same grid on a LocalCluster of 2 workers against 1
worker (goal >= 1.8x), and the mean cost per point on 1 worker with continuation
(``solve_line``, goal <= 0.15 s) against the same points solved cold and alone (``solve(T)``),
all in the same run. The load average at the start and the end is reported: other jobs may
share the machine.

Grid: hand 2, T 0.60-0.70 s by 5 ms (21 T), spacings 0.22-0.29 m by 10 mm (8 lines, 168
points; ``--quick``: 2 lines). A unit is a whole line, so a grid of few lines cannot keep 2
workers equally busy; the default atlas has 42. The compiled solver is built (or loaded) before the clock starts,
as a user's workers would find it on disk.
"""

from __future__ import annotations

import os
import tempfile
import time

import numpy as np


def run(quick: bool = False) -> list[dict]:
    from brachiation_mj.planning import collocation
    from brachiation_mj.studies import atlas

    spacings = (0.24, 0.25) if quick else tuple(round(0.22 + 0.01 * k, 2) for k in range(8))
    Ts = tuple(np.round(np.arange(0.60, 0.70 + 1e-9, 0.005), 3))
    grid = atlas.make_grid(hand=(2,), T=Ts, spacing=spacings)
    collocation.problem(cache="auto")  # the compiled entry, on disk for the workers
    load0 = os.getloadavg()[0]
    walls = {}
    stores = {}
    with tempfile.TemporaryDirectory() as tmp:
        for workers in (1, 2):
            t0 = time.perf_counter()
            atlas.run_sweep(grid, f"{tmp}/w{workers}.zarr", workers=workers)
            walls[workers] = time.perf_counter() - t0
            from brachiation_mj.studies.atlas_store import open_dataset

            ds = open_dataset(f"{tmp}/w{workers}.zarr")
            stores[workers] = (ds["feasible"].values.copy(), ds["effort"].values.copy(),
                               ds["solve_time_s"].values.copy())
    same = bool(np.array_equal(stores[1][0], stores[2][0])
                and np.allclose(stores[1][1], stores[2][1], rtol=1e-9, equal_nan=True))
    per_point = float(np.nanmean(stores[1][2]))
    # the cold single-point solve of a sample of the same points (every 5th T of the first line)
    sample = Ts[::5]
    t0 = time.perf_counter()
    for T in sample:
        collocation.solve(T, spacing=(spacings[0], spacings[0]))
    cold = (time.perf_counter() - t0) / len(sample)
    load1 = os.getloadavg()[0]
    n = grid.size
    return [
        {"name": f"sweep of {n} points, LocalCluster of 2 workers (load average {load0:.1f} -> {load1:.1f}; "
                 f"same results as 1 worker: {same})",
         "value": walls[2], "unit": "s", "baseline_name": "the same grid on 1 worker", "baseline_value": walls[1],
         "ratio": walls[1] / walls[2], "goal": ">= 1.8x, same results", "met": walls[1] / walls[2] >= 1.8 and same},
        {"name": "mean solve time per point on 1 worker (solve_line: anchor + continuation)",
         "value": per_point, "unit": "s", "baseline_name": f"cold solve(T) alone, mean of {len(sample)} points",
         "baseline_value": cold, "ratio": cold / per_point, "goal": "<= 0.15 s", "met": per_point <= 0.15},
    ]
