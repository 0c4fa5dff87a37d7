"""Fixed-T verdicts: the warm fixed-T solve (goal <= 1 s; the problem built and the least-effort
swing known in the process) of this checkout beside another one's (``--baseline DIR``, e.g. the
main checkout before the change), each in a fresh process, in one run; and for each hand and
docking on/off, the fixed-T answer on a grid of T against the window (``--grid STEP``).

    python scripts/benchmarks/verdicts.py --baseline /work/main --hand 2 --T 0.62,0.64
    python scripts/benchmarks/verdicts.py --grid 0.005 --hand 1,2 --dock 0.06,0
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

_WARM = """
import json, sys, time
sys.path.insert(0, {root!r})
from brachiation_mj.planning import collocation
hand, dock, Ts = {hand!r}, {dock!r}, {Ts!r}
collocation.solve(Ts[0], hand=hand, dock_time_s=dock)  # builds, loads and finds the branch
out = []
for T in Ts:
    t0 = time.perf_counter()
    r = collocation.solve(T, hand=hand, dock_time_s=dock)
    out.append({{"T": T, "wall_s": time.perf_counter() - t0, "feasible": r.feasible,
                "margin_nm": r.envelope_margin_min_nm, "effort": r.effort_n2m2s}})
print(json.dumps(out))
"""

_GRID = """
import json, sys
import numpy as np
sys.path.insert(0, {root!r})
from brachiation_mj.planning import collocation
hand, dock, step = {hand!r}, {dock!r}, {step!r}
w = collocation.solve("auto", hand=hand, dock_time_s=dock)
lo, hi = w.window_s
Ts = [round(float(T), 3) for T in np.arange(np.ceil((lo - 2 * step) / step) * step, hi + 2 * step + 1e-9, step)]
rows = []
for T in Ts:
    r = collocation.solve(T, hand=hand, dock_time_s=dock)
    rows.append({{"T": T, "inside": lo <= T <= hi, "feasible": r.feasible, "margin_nm": r.envelope_margin_min_nm}})
print(json.dumps({{"window": [lo, hi], "rows": rows}}))
"""


def run(code: str) -> object:
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--baseline", default=None, help="another checkout to time beside this one")
    p.add_argument("--hand", default="2")
    p.add_argument("--dock", default="0.06")
    p.add_argument("--T", default="0.62,0.64", help="swing times of the warm timing (s)")
    p.add_argument("--grid", type=float, default=None, help="step (s) of the grid against the window")
    args = p.parse_args()
    here = str(Path(__file__).resolve().parents[2])
    hands = [int(h) for h in args.hand.split(",")]
    docks = [float(d) for d in args.dock.split(",")]
    Ts = [float(T) for T in args.T.split(",")]
    report: dict = {}
    for hand in hands:
        for dock in docks:
            key = f"hand {hand}, dock {dock}"
            if args.grid:
                g = run(_GRID.format(root=here, hand=hand, dock=dock, step=args.grid))
                agree = sum(r["inside"] == r["feasible"] for r in g["rows"])
                bad = [r["margin_nm"] for r in g["rows"] if r["feasible"] and r["margin_nm"] < 0.0]
                report[key] = {**g, "agree": f"{agree} of {len(g['rows'])}", "negative_margins": len(bad)}
                continue
            report[key] = {"after": run(_WARM.format(root=here, hand=hand, dock=dock, Ts=Ts))}
            if args.baseline:
                report[key]["before"] = run(_WARM.format(root=args.baseline, hand=hand, dock=dock, Ts=Ts))
    print(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
