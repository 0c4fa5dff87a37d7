"""Collocation speed: a motor-feasible optimum at fixed T (goal <= 1 s), the free-T search
(goal <= 5 s), and a cold process's fixed-T solve with the compiled solver cache (goal <= 0.5 s)
beside a cold process building the problem afresh, each beside a baseline measured in the same run.

The cache entry is compiled first if there is none (once per machine; minutes, reported).

Also: ``solve_sequence`` (the sweep's work unit: a run of neighbouring T by warm-started
continuation), mean wall per point (goal <= 0.15 s) beside the same points solved alone cold
(``solve(T)`` each, problem built); and a cold plan of one swing (``plan_cache.plan`` in a new
process, empty plan cache, compiled solver cache present; goal <= 0.5 s) beside the plan read
back from the plan cache in the same process."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

_COLD = """
import json, time
t0 = time.perf_counter()
from brachiation_mj.planning import collocation
t1 = time.perf_counter()
r = collocation.solve({T!r}, solver_cache={mode!r})
t2 = time.perf_counter()
print(json.dumps({{"import_s": t1 - t0, "solve_wall_s": r.wall_time_s, "total_s": t2 - t0,
                  "effort": r.effort_n2m2s, "feasible": r.feasible}}))
"""


def _cold(T: float, mode: str) -> dict:
    """``collocation.solve(T)`` in a fresh Python process (nothing built or imported yet)."""
    out = subprocess.run(
        [sys.executable, "-c", _COLD.format(T=T, mode=mode)],
        check=True,
        capture_output=True,
        text=True,
        env=dict(os.environ),
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


_PLAN = """
import json, os, time
t0 = time.perf_counter()
from brachiation_mj.planning import plan_cache
t1 = time.perf_counter()
p = plan_cache.plan({T!r}, hand={hand!r})
t2 = time.perf_counter()
q = plan_cache.plan({T!r}, hand={hand!r})
print(json.dumps({{"import_s": t1 - t0, "plan_s": p.plan_time_s, "cached": p.cached, "again_s": q.plan_time_s,
                  "again_cached": q.cached, "feasible": p.feasible}}))
"""


def _cold_plan(T: float, hand: int, plans_dir: str) -> dict:
    """One swing planned in a fresh process with an empty plan cache (``plans_dir``); the
    compiled solver cache is read from its usual place."""
    env = dict(os.environ)
    redirect = f"plan_cache.cache_root = lambda: __import__('pathlib').Path({plans_dir!r})"
    code = _PLAN.format(T=T, hand=hand).replace(
        "from brachiation_mj.planning import plan_cache", "from brachiation_mj.planning import plan_cache\n" + redirect
    )
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True, env=env)
    return json.loads(out.stdout.strip().splitlines()[-1])


_NEAR = """
import json, time
from brachiation_mj.planning import collocation, plan_cache
from brachiation_mj.robot.params import bar_spacing
x0 = bar_spacing()
near_s, method, feasible, again = [], [], True, True
for hand in (1, 2):
    base = plan_cache.plan("auto", hand=hand, spacing=(x0, x0), height=(0.0, 0.0))
    if FILL:
        continue
    gap = dict(hand=hand, spacing=(0.97 * x0, 1.08 * x0), height=(0.012, -0.007))
    t0 = time.perf_counter()
    p = plan_cache.plan_near(base.trajectory, base.key, **gap)
    near_s.append(time.perf_counter() - t0)
    method.append(p.figures["method"])
    feasible = feasible and p.feasible
    again = again and plan_cache.plan_near(base.trajectory, base.key, **gap).cached
if FILL:
    raise SystemExit(0)
t0 = time.perf_counter()
collocation.solve("auto", **gap)
print(json.dumps({"near_s": near_s, "method": "/".join(method), "feasible": feasible, "again_cached": again,
                  "auto_s": time.perf_counter() - t0}))
"""


def _cold_near(plans_dir: str, fill: bool = False) -> dict | None:
    """A new process: the regular swing of each hand from the plan cache ``plans_dir``, then an
    irregular gap of each planned cold from it (``plan_near``), and read back; the same gap
    by ``solve(T="auto")`` as the baseline."""
    redirect = f"plan_cache.cache_root = lambda: __import__('pathlib').Path({plans_dir!r})"
    head = "from brachiation_mj.planning import collocation, plan_cache"
    code = f"FILL = {fill!r}\n" + _NEAR.replace(head, head + "\n" + redirect)
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True, env=dict(os.environ))
    return None if fill else json.loads(out.stdout.strip().splitlines()[-1])


def sequence_rows(quick: bool) -> list[dict]:
    """solve_sequence vs the same points solved alone, and the cold plan of one swing."""
    import tempfile

    from brachiation_mj.planning import collocation

    collocation.problem()
    # from the least-effort T (where a cold solve finds the feasible branch) down by 5 ms steps,
    # inside the window [0.597, 0.665] s
    Ts = [round(0.646 - 0.005 * k, 3) for k in range(4 if quick else 10)]
    t0, c0 = time.perf_counter(), time.process_time()
    pts = collocation.solve_sequence(Ts)
    seq = (time.perf_counter() - t0) / len(Ts)
    seq_cpu = (time.process_time() - c0) / len(Ts)
    t0 = time.perf_counter()
    alone = [collocation.solve(T) for T in Ts]
    cold = (time.perf_counter() - t0) / len(Ts)
    agree = all(
        p.feasible == a.feasible and (not p.feasible or abs(p.effort_n2m2s - a.effort_n2m2s) <= 1e-6 * a.effort_n2m2s)
        for p, a in zip(pts, alone)
    )
    with tempfile.TemporaryDirectory() as tmp:
        plan = _cold_plan(0.646, 2, tmp)
        _cold_near(tmp, fill=True)  # the regular swings into this plan cache (solve("auto"), seconds)
        near = _cold_near(tmp)
    return [
        {
            "name": f"solve_sequence, {len(Ts)} T from {Ts[0]} s down by 5 ms, mean wall per point "
            f"(CPU {seq_cpu:.3f} s; {sum(p.feasible for p in pts)} feasible)",
            "value": seq,
            "unit": "s",
            "baseline_name": "the same points solved alone (cold solve(T), problem built)",
            "baseline_value": cold,
            "ratio": cold / seq,
            "goal": "<= 0.15 s, agreeing with solve alone",
            "met": seq <= 0.15 and agree,
        },
        {
            "name": "cold plan of one swing (new process, empty plan cache, T=0.646 s hand 2)",
            "value": plan["plan_s"],
            "unit": "s",
            "baseline_name": "the same plan read from the plan cache",
            "baseline_value": plan["again_s"],
            "ratio": plan["plan_s"] / max(plan["again_s"], 1e-9),
            "goal": "<= 0.5 s; cached ~0",
            "met": plan["plan_s"] <= 0.5 and plan["again_cached"] and plan["feasible"],
        },
        {
            "name": f"cold plan of an irregular gap from the regular swing (plan_near, new process; hand 1 "
            f"{near['near_s'][0]:.3f} s, hand 2 {near['near_s'][1]:.3f} s; {near['method']})",
            "value": max(near["near_s"]),
            "unit": "s",
            "baseline_name": "the same gap by solve(T='auto')",
            "baseline_value": near["auto_s"],
            "ratio": near["auto_s"] / max(near["near_s"]),
            "goal": "<= 0.5 s; cached ~0",
            "met": max(near["near_s"]) <= 0.5 and near["again_cached"] and near["feasible"],
        },
    ]


def run(quick: bool) -> list[dict]:
    from brachiation_mj.planning import collocation

    t0 = time.perf_counter()
    collocation.problem(cache="off")  # build once (cached), as every later solve in a process reuses it
    build = time.perf_counter() - t0
    t0 = time.perf_counter()
    auto = collocation.solve("auto", solver_cache="off")
    wall_auto = time.perf_counter() - t0
    T = auto.T  # the least-effort T: a motor-feasible optimum exists there
    t0 = time.perf_counter()
    res = collocation.solve(T, solver_cache="off")
    fixed = time.perf_counter() - t0
    # baseline, same run: a fresh problem with IPOPT's stock options (adaptive mu, bound
    # relaxation), built and solved from the same guess
    t0 = time.perf_counter()
    base = collocation.CollocationProblem(
        ipopt_options={"ipopt.mu_strategy": "adaptive", "ipopt.bound_relax_factor": 1e-8}, cache="off"
    )
    free = base.solve_nlp((T, T), base.initial_guess(T), mode="free")
    base.solve_nlp((T, T), free["x"], mode="effort")
    baseline = time.perf_counter() - t0
    # cold processes: with the compiled solver cache, and building the problem afresh
    from brachiation_mj.planning.collocation.problem import CollocationProblem

    compiled_now = CollocationProblem(cache="load").cache_path is None  # no entry on disk yet
    t0 = time.perf_counter()
    CollocationProblem(cache="build")  # compiles and stores the entry on a miss
    compile_s = time.perf_counter() - t0
    repeats = 1 if quick else 3
    warm = min((_cold(T, "load") for _ in range(repeats)), key=lambda d: d["solve_wall_s"])
    fresh = min((_cold(T, "off") for _ in range(repeats)), key=lambda d: d["solve_wall_s"])
    same = abs(warm["effort"] - fresh["effort"]) <= 1e-9 * fresh["effort"] and warm["feasible"] == fresh["feasible"]
    rows = [
        {
            "name": f"collocation cold process, fixed T={T:.3f} s, compiled solver cache (solve wall)",
            "value": warm["solve_wall_s"],
            "unit": "s",
            "baseline_name": "cold process building the problem",
            "baseline_value": fresh["solve_wall_s"],
            "ratio": fresh["solve_wall_s"] / warm["solve_wall_s"],
            "goal": "<= 0.5 s, same effort",
            "met": warm["solve_wall_s"] <= 0.5 and same,
        },
        {
            "name": "collocation cold process incl. imports, compiled solver cache",
            "value": warm["total_s"],
            "unit": "s",
            "baseline_name": "cold process building the problem, incl. imports",
            "baseline_value": fresh["total_s"],
            "ratio": fresh["total_s"] / warm["total_s"],
            "goal": "info",
            "met": True,
        },
        {
            "name": "collocation solver cache: compile once" if compiled_now else "collocation solver cache: load",
            "value": compile_s,
            "unit": "s",
            "baseline_name": "-",
            "baseline_value": compile_s,
            "ratio": 1.0,
            "goal": "info",
            "met": True,
        },
        {
            "name": f"collocation fixed T={T:.3f} s (built problem)",
            "value": fixed,
            "unit": "s",
            "baseline_name": "fresh build + stock IPOPT options",
            "baseline_value": baseline,
            "ratio": baseline / fixed,
            "goal": "<= 1 s, feasible",
            "met": fixed <= 1.0 and res.feasible,
        },
        {
            "name": "collocation problem build (once per process)",
            "value": build,
            "unit": "s",
            "baseline_name": "-",
            "baseline_value": build,
            "ratio": 1.0,
            "goal": "info",
            "met": True,
        },
        {
            "name": "collocation free-T search",
            "value": wall_auto,
            "unit": "s",
            "baseline_name": "fixed-T solve x solves in the search",
            "baseline_value": fixed * max(1, len(auto.scan) + 2),
            "ratio": fixed * max(1, len(auto.scan) + 2) / wall_auto,
            "goal": "<= 5 s",
            "met": wall_auto <= 5.0,
        },
    ]
    return rows + sequence_rows(quick)


if __name__ == "__main__":
    rows = sequence_rows(quick=False) if "--sequence" in sys.argv else run(quick=False)
    for row in rows:
        print(row)
