"""Fixed-T verdicts: how fast a fixed-T swing is solved on its problem's branch, and whether
the fixed-T answers agree with the window.

Warm (the compiled solver built, the problem's branch known, in one process): the fixed-T
solve (:func:`brachiation_mj.planning.collocation.solve` at T, goal <= 1 s) beside, in the
same run, the same T solved from the quintic guess alone (the cold start, refined and judged
the same way). Agreement: for each hand and docking on and off, ``solve(T)`` on a grid of T
across the window (5 ms; ``--quick``: 20 ms, hand 2) and one step outside each edge: feasible
exactly inside the window, and no swing called feasible with a negative margin at the played
samples.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
GOAL_S = 1.0

_WARM = """
import json, time
from brachiation_mj.planning import collocation
from brachiation_mj.planning.collocation.played import refine
from brachiation_mj.planning.collocation.result import measure
from brachiation_mj.planning.collocation.swing_problem import swing_problem
from brachiation_mj.planning.collocation.violation import quintic_effort
hand, Ts = {hand!r}, {Ts!r}
collocation.solve(Ts[0], hand=hand, solver_cache="build")  # compiles, finds the branch
prob = swing_problem(hand=hand, solver_cache="build").prob
out = []
for T in Ts:
    t0 = time.perf_counter()
    r = collocation.solve(T, hand=hand, solver_cache="build")
    wall = time.perf_counter() - t0
    t0 = time.perf_counter()
    cold = measure(prob, refine(prob, quintic_effort(prob, T, 0.0)[0]), 0.0, 0.0)
    out.append({{"T": T, "wall_s": wall, "feasible": r.feasible, "cold_s": time.perf_counter() - t0,
                "cold_feasible": cold.feasible}})
print(json.dumps(out))
"""

_GRID = """
import json
import numpy as np
from brachiation_mj.planning import collocation
from brachiation_mj.planning.collocation.played import refine
from brachiation_mj.planning.collocation.result import measure
from brachiation_mj.planning.collocation.swing_problem import swing_problem
from brachiation_mj.planning.collocation.violation import quintic_effort
hand, dock, step = {hand!r}, {dock!r}, {step!r}
prob = swing_problem(hand=hand, dock_time_s=dock).prob
w = collocation.solve("auto", hand=hand, dock_time_s=dock)
lo, hi = w.window_s
inside = [round(float(T), 4) for T in np.arange(np.ceil(lo / step - 1e-9) * step, hi + 1e-9, step)]
rows = []
for T in [round(inside[0] - step, 4), *inside, round(inside[-1] + step, 4)]:
    r = collocation.solve(T, hand=hand, dock_time_s=dock)
    cold = measure(prob, refine(prob, quintic_effort(prob, T, 0.0)[0]), 0.0, 0.0)
    rows.append({{"T": T, "inside": lo <= T <= hi, "feasible": r.feasible, "margin_nm": r.envelope_margin_min_nm,
                 "cold_feasible": cold.feasible}})
print(json.dumps({{"window": [lo, hi], "rows": rows}}))
"""


def _run(code: str) -> object:
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True, cwd=ROOT)
    return json.loads(out.stdout.strip().splitlines()[-1])


def run(quick: bool) -> list[dict]:
    rows = []
    for r in _run(_WARM.format(hand=2, Ts=[0.625, 0.655] if not quick else [0.625])):
        rows.append(
            {
                "name": f"warm fixed-T solve, hand 2, T = {r['T']} s (branch known, compiled solver)",
                "value": r["wall_s"],
                "unit": "s",
                "baseline_name": "the same T from the quintic guess alone"
                + ("" if r["cold_feasible"] else " (answers infeasible)"),
                "baseline_value": r["cold_s"],
                "ratio": r["wall_s"] / r["cold_s"],
                "goal": f"<= {GOAL_S} s, feasible",
                "met": r["wall_s"] <= GOAL_S and r["feasible"],
            }
        )
    cases = [(2, 0.06)] if quick else [(2, 0.06), (2, 0.0), (1, 0.06), (1, 0.0)]
    step = 0.02 if quick else 0.005
    for hand, dock in cases:
        g = _run(_GRID.format(hand=hand, dock=dock, step=step))
        agree = sum(r["inside"] == r["feasible"] for r in g["rows"])
        cold = sum(r["inside"] == r["cold_feasible"] for r in g["rows"])
        negative = sum(r["feasible"] and r["margin_nm"] < 0.0 for r in g["rows"])
        lo, hi = g["window"]
        rows.append(
            {
                "name": f"fixed-T answers agreeing with the window [{lo:.4f}, {hi:.4f}] s, hand {hand}, "
                f"docking {'on' if dock else 'off'}, {step * 1e3:g} ms grid",
                "value": agree,
                "unit": f"of {len(g['rows'])}",
                "baseline_name": "the same Ts solved from the quintic guess alone",
                "baseline_value": cold,
                "ratio": agree / max(cold, 1),
                "goal": f"all, none feasible with a negative margin ({negative} here)",
                "met": agree == len(g["rows"]) and negative == 0,
            }
        )
    return rows


if __name__ == "__main__":
    print(json.dumps(run("--quick" in sys.argv), indent=2))
