"""The atlas sweep on dask.distributed: the same grid on a LocalCluster of 2 workers against 1
worker (goal >= 1.8x), and the mean cost per point on 1 worker with continuation
(``solve_line``, goal <= 0.15 s) against the same points solved cold and alone (``solve(T)``),
all in the same run. The load average at the start and the end is reported: other jobs may
share the machine.

Grid: hand 2, T 0.60-0.70 s by 5 ms (21 T), spacings 0.22-0.29 m by 10 mm (8 lines, 168
points; ``--quick``: 2 lines). A unit is a whole line, so a grid of few lines cannot keep 2
workers equally busy; the default atlas has 42. The compiled solver is built (or loaded) before
the clock starts, as a user's workers would find it on disk.

A machine's own speed may drift within minutes by more than the effect measured. So the
phases run in the order 1, 2, 2, 1 workers (ABBA: a drift linear in time weighs both sides
alike) and the speed-up is the ratio of the two sides' summed walls; each adjacent pair's ratio
is reported too. Beside it, each run's busy fraction: the summed wall of the points solved
(``solve_time_s`` in the store, measured in the workers) over workers x the run's wall (1.0:
no start-up and no idle worker), and the points' summed wall on 2 workers over that on 1 (above
1: the two workers slow each other, or the machine was slower while they ran). The speed-up is
2 x (busy on 2 / busy on 1) / (that ratio).
"""

from __future__ import annotations

import os
import tempfile
import time

import numpy as np

#: The order of the phases (workers per run): ABBA.
ORDER: tuple[int, ...] = (1, 2, 2, 1)


def run(quick: bool = False) -> list[dict]:
    from brachiation_mj.planning import collocation
    from brachiation_mj.studies import atlas
    from brachiation_mj.studies.atlas_store import open_dataset

    spacings = (0.24, 0.25) if quick else tuple(round(0.22 + 0.01 * k, 2) for k in range(8))
    Ts = tuple(np.round(np.arange(0.60, 0.70 + 1e-9, 0.005), 3))
    grid = atlas.make_grid(hand=(2,), T=Ts, spacing=spacings)
    collocation.problem(cache="auto")  # the compiled entry, on disk for the workers
    load0 = os.getloadavg()[0]
    runs: list[tuple[int, float]] = []  # (workers, wall) in the order run
    busy: dict[int, list[float]] = {1: [], 2: []}
    work: dict[int, float] = {1: 0.0, 2: 0.0}  # summed wall of the points solved (s)
    per_point: list[float] = []
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for k, workers in enumerate(ORDER):
            store = f"{tmp}/run{k}_w{workers}.zarr"
            t0 = time.perf_counter()
            atlas.run_sweep(grid, store, workers=workers)
            wall = time.perf_counter() - t0
            runs.append((workers, wall))
            ds = open_dataset(store)
            times = ds["solve_time_s"].values
            results.append((ds["feasible"].values.copy(), ds["effort"].values.copy()))
            work[workers] += float(np.nansum(times))
            busy[workers].append(float(np.nansum(times)) / (workers * wall))
            if workers == 1:
                per_point.append(float(np.nanmean(times)))
    same = all(
        np.array_equal(results[0][0], f) and np.allclose(results[0][1], e, rtol=1e-9, equal_nan=True)
        for f, e in results[1:]
    )
    walls = {w: [t for k, t in runs if k == w] for w in (1, 2)}
    ratio = sum(walls[1]) / sum(walls[2])
    # adjacent pairs of the ABBA order: (run 0, run 1) and (run 3, run 2)
    pairs = [walls[1][0] / walls[2][0], walls[1][1] / walls[2][1]]
    # the cold single-point solve of a sample of the same points (every 5th T of the first line)
    sample = Ts[::5]
    t0 = time.perf_counter()
    for T in sample:
        collocation.solve(T, spacing=(spacings[0], spacings[0]))
    cold = (time.perf_counter() - t0) / len(sample)
    load1 = os.getloadavg()[0]
    n = grid.size
    mean_point = float(np.mean(per_point))
    walls_txt = ", ".join(f"{w} worker(s) {t:.1f} s" for w, t in runs)
    return [
        {
            "name": f"sweep of {n} points, LocalCluster of 2 workers, runs in the order 1, 2, 2, 1 workers "
            f"({walls_txt}; pair ratios {pairs[0]:.2f}x, {pairs[1]:.2f}x; busy fraction {busy[1][0]:.3f}, "
            f"{busy[1][1]:.3f} on 1 worker, {busy[2][0]:.3f}, {busy[2][1]:.3f} on 2; the points' summed wall "
            f"on 2 workers {work[2] / work[1]:.3f}x that on 1; load average {load0:.1f} -> {load1:.1f}; "
            f"same results in all four runs: {same})",
            "value": sum(walls[2]),
            "unit": "s",
            "baseline_name": "the same grid on 1 worker, twice",
            "baseline_value": sum(walls[1]),
            "ratio": ratio,
            "goal": ">= 1.8x, same results",
            "met": ratio >= 1.8 and same,
        },
        {
            "name": "mean solve time per point on 1 worker (solve_line: anchor + continuation; both 1-worker runs)",
            "value": mean_point,
            "unit": "s",
            "baseline_name": f"cold solve(T) alone, mean of {len(sample)} points",
            "baseline_value": cold,
            "ratio": cold / mean_point,
            "goal": "<= 0.15 s",
            "met": mean_point <= 0.15,
        },
    ]
