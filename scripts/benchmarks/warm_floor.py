"""The floor under the atlas's cost per point (the sweep's goal: <= 0.15 s a point on 1 worker):
what IPOPT's warm start costs when its start is perfect.

A line of the atlas (``solve_line``: hand 1 and hand 2 at 0.25 m, T 0.50-0.90 s by 5 ms;
``--quick``: hand 2, 0.60-0.70 s) is solved as the sweep solves it, with every fixed-T solve
recorded. Then each point's last converged solve is solved again, warm, with the line's own
options (:data:`~brachiation_mj.planning.collocation.problem.LINE_WARM_OPTIONS`), from that
solve's own optimum and multipliers: the start no predictor can better. Its iterations and
wall a point are a floor for any continuation that warm-starts IPOPT as the line does (IPOPT
re-centres a warm start at ``mu_init`` and takes the barrier parameter down again), beside the
line's own iterations and wall a point in the same run. Beside them, how far apart the
optima of neighbouring least-slack points are (the first stretched to the second's T, as the
line's predictor stretches it): the distance a predictor from the neighbours would have to
close.
"""

from __future__ import annotations

import importlib
import time

import numpy as np


def _floor(T_range: str, hand: int, spacing: float) -> dict:
    problem_module = importlib.import_module("brachiation_mj.planning.collocation.problem")
    from brachiation_mj.planning.collocation import solve_line
    from brachiation_mj.planning.collocation.violation import stretched
    from brachiation_mj.studies.atlas_store import parse_range

    cls = problem_module.CollocationProblem
    solve_nlp = cls.solve_nlp
    last: dict[float, tuple] = {}  # T -> (problem, T bounds, converged solve, its keywords)

    def recording(self, T_bounds, x0, **kw):
        out = solve_nlp(self, T_bounds, x0, **kw)
        if out["success"] and T_bounds[0] == T_bounds[1]:
            last[round(float(T_bounds[0]), 6)] = (self, T_bounds, out, kw)
        return out

    cls.solve_nlp = recording
    try:
        t0 = time.perf_counter()
        pts = solve_line(parse_range("T", T_range), hand=hand, spacing=spacing)
        line_wall = time.perf_counter() - t0
    finally:
        cls.solve_nlp = solve_nlp
    its, walls = [], []
    for p in pts:
        if round(p.T, 6) not in last:  # no solve of this point converged (warm_failed): nothing to re-solve
            continue
        prob, T_bounds, out, kw = last[round(p.T, 6)]
        t0 = time.perf_counter()
        again = solve_nlp(
            prob,
            T_bounds,
            out["x"],
            margin=kw.get("margin", 0.0),
            mode=kw.get("mode", "effort"),
            lam=out["lam"],
            warm="line",
        )
        walls.append(time.perf_counter() - t0)
        its.append(again["iterations"])
    # how far a neighbour is: neighbouring least-slack optima, the first stretched to the second's T
    dq, dacc, acc = [], [], []
    Ts = sorted(last)
    for Ta, Tb in zip(Ts, Ts[1:]):
        (prob, _, a, kwa), (_, _, b, kwb) = last[Ta], last[Tb]
        if kwa.get("mode") == kwb.get("mode") == "slack":
            n = 3 * prob.M
            d = np.abs(stretched(prob, a["x"], Tb) - b["x"])
            dq.append(d[:n].max())
            dacc.append(d[2 * n : 3 * n].max())
            acc.append(np.abs(b["x"][2 * n : 3 * n]).max())
    return {
        "points": len(pts),
        "floored": len(its),
        "line_its": sum(p.iterations for p in pts),
        "line_wall": line_wall,
        "floor_its": sum(its),
        "floor_median": float(np.median(its)),
        "floor_wall": sum(walls),
        "pairs": len(dq),
        "dq": float(np.median(dq)) if dq else float("nan"),
        "dacc": float(np.median(dacc)) if dacc else float("nan"),
        "acc": float(np.median(acc)) if acc else float("nan"),
    }


def run(quick: bool = False) -> list[dict]:
    from brachiation_mj.planning import collocation

    collocation.problem(cache="auto")  # the compiled entry, as the sweep's workers find it
    lines = [("0.60:0.70:0.005", 2, 0.25)] if quick else [("0.50:0.90:0.005", 1, 0.25), ("0.50:0.90:0.005", 2, 0.25)]
    rows = []
    for T_range, hand, spacing in lines:
        f = _floor(T_range, hand, spacing)
        n = f["points"]
        floor_point = f["floor_wall"] / f["floored"]
        rows.append(
            {
                "name": (
                    f"floor a point, hand {hand} at {spacing} m, T {T_range} s ({n} points): each point re-solved "
                    f"warm from its own optimum and multipliers ({f['floored']} of them converged in the line), "
                    f"{f['floor_its'] / f['floored']:.1f} IPOPT iterations a point "
                    f"(median {f['floor_median']:.0f}) against the line's {f['line_its'] / n:.1f}, "
                    f"{1000.0 * f['floor_wall'] / f['floor_its']:.2f} ms an iteration; {f['pairs']} pairs of "
                    f"neighbouring least-slack optima, the first time-scaled to the second's T, differ by a median "
                    f"of {f['dq']:.3f} rad in their largest angle change and {f['dacc']:.0f} rad/s^2 in their "
                    f"largest acceleration change (largest accelerations: median {f['acc']:.0f} rad/s^2)"
                ),
                "value": floor_point,
                "unit": "s",
                "baseline_name": "the line's own wall a point (solve_line)",
                "baseline_value": f["line_wall"] / n,
                "ratio": f["line_wall"] / f["floor_wall"],
                "goal": "<= 0.15 s (the sweep's goal a point: reachable only above this floor)",
                "met": floor_point <= 0.15,
            }
        )
    return rows
