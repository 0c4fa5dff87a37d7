"""A solver of another kind on the atlas's warm least-slack points (the sweep's goal: <= 0.15 s a
point on 1 worker): a filter SQP whose QPs are solved by an active-set method, beside IPOPT.

The warm-started IPOPT continuation has a floor (``warm_floor``): IPOPT re-centres a warm start
at ``mu_init`` and takes the barrier parameter down again, 20-28 iterations a point even from the
point's own optimum. An SQP method keeps no barrier; its QPs are solved by an active-set method,
which suits the least-slack swings (about 1,250 active rows on 1,258 free variables). The one
such solver CasADi ships with every subproblem solver it needs is Uno's ``filtersqp`` preset
(Fletcher and Leyffer's trust-region filter SQP, its QPs solved by BQPD). This benchmark solves
hand 2's line at 0.25 m from 0.670 s as the sweep does, then solves each of its next least-slack
points again from the neighbour's swing stretched to the point's T (the line's own predictor),
once with the line's IPOPT options (from the neighbour's multipliers as well) and once with Uno
(CasADi hands Uno the primal start only). Both evaluate compiled functions at -O2: IPOPT the
line's own (the solver cache), Uno CasADi's JIT of the same NLP (built in a twin of the line's
problem; its compilation, once, is not counted). Uncompiled, Uno spent most of its time
evaluating Hessian-vector products (BQPD asks for one at each of its own steps); compiled, in
BQPD itself. Each figure is the CPU a point, its baseline IPOPT's on the same points in the same
run.
"""

from __future__ import annotations

import contextlib
import importlib
import os
import time

import numpy as np


def _line(T_range: str, hand: int, spacing: float) -> tuple[object, dict[float, dict]]:
    problem_module = importlib.import_module("brachiation_mj.planning.collocation.problem")
    from brachiation_mj.planning.collocation import solve_line
    from brachiation_mj.studies.atlas_store import parse_range

    cls = problem_module.CollocationProblem
    solve_nlp = cls.solve_nlp
    last: dict[float, dict] = {}
    probs: list = []

    def recording(self, T_bounds, x0, **kw):
        out = solve_nlp(self, T_bounds, x0, **kw)
        probs.append(self)
        if out["success"] and T_bounds[0] == T_bounds[1]:
            last[round(float(T_bounds[0]), 6)] = {**out, "mode": kw.get("mode", "effort")}
        return out

    cls.solve_nlp = recording
    try:
        solve_line(parse_range("T", T_range), hand=hand, spacing=spacing)
    finally:
        cls.solve_nlp = solve_nlp
    return probs[-1], last


def _twin(prob) -> tuple[object, dict]:
    """A twin of ``prob`` built in memory (no solver cache), and its NLP (CasADi's dict)."""
    import casadi as ca

    problem_module = importlib.import_module("brachiation_mj.planning.collocation.problem")
    captured: dict = {}
    real = ca.nlpsol

    def capture(name, plugin, nlp, opts=None):
        captured.setdefault("nlp", nlp)
        return real(name, plugin, nlp, opts or {})

    problem_module.ca.nlpsol = capture
    try:
        twin = problem_module.CollocationProblem(prob.spec, cache="off")
    finally:
        problem_module.ca.nlpsol = real
    if "nlp" not in captured:  # a twin of this key was already built in this process
        raise RuntimeError("the twin's NLP was not built in this process")
    return twin, captured["nlp"]


def _bounds(twin, T: float) -> dict:
    """IPOPT's and Uno's bounds of a least-slack solve at a fixed T (as ``solve_nlp`` sets them)."""
    M, n = twin.M, 3 * twin.M
    lbx, ubx = np.full(twin.n_x, -np.inf), np.full(twin.n_x, np.inf)
    for base, first, final in ((0, twin.q_start, twin.q_end), (n, np.zeros(3), np.zeros(3))):
        lbx[base : base + 3] = ubx[base : base + 3] = first
        lbx[base + 3 * (M - 1) : base + 3 * M] = ubx[base + 3 * (M - 1) : base + 3 * M] = final
    lbx[3 * n] = ubx[3 * n] = T
    lbx[3 * n + 1], ubx[3 * n + 1] = twin.slack_bounds()
    return {
        "lbx": lbx,
        "ubx": ubx,
        "lbg": twin.functions.lbg,
        "ubg": twin.functions.ubg,
        "p": [0.0, 1e-3, 1.0, *twin.bar_params],
    }


@contextlib.contextmanager
def _quiet_stdout():
    """Uno writes a line for every fixed variable to the process's stdout, whatever its logger."""
    import sys

    sys.stdout.flush()
    saved = os.dup(1)
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), 1)
        try:
            yield
        finally:
            os.dup2(saved, 1)
            os.close(saved)


def run(quick: bool = False) -> list[dict]:
    import casadi as ca

    from brachiation_mj.planning import collocation
    from brachiation_mj.planning.collocation.violation import stretched

    collocation.problem(cache="auto")
    T_range = "0.670:0.680:0.005" if quick else "0.670:0.690:0.005"
    prob, last = _line(T_range, 2, 0.25)
    twin, nlp = _twin(prob)
    jit = {"jit": True, "compiler": "shell", "jit_options": {"flags": ["-O2", "-ffp-contract=off"], "verbose": False}}
    uno = ca.nlpsol(
        "uno_filtersqp",
        "uno",
        nlp,
        {"uno": {"preset": "filtersqp", "logger": "SILENT"}, "print_time": False, "error_on_fail": False, **jit},
    )
    Ts = sorted(T for T, out in last.items() if out["mode"] == "slack")
    rows_ipopt, rows_uno = [], []
    for before, T in zip(Ts, Ts[1:]):
        start = stretched(twin, last[before]["x"], T)
        c0 = time.process_time()
        ip = prob.solve_nlp((T, T), start, mode="slack", lam=last[before]["lam"], warm="line")
        rows_ipopt.append((time.process_time() - c0, ip["iterations"], ip["s"], ip["success"]))
        c0 = time.process_time()
        with _quiet_stdout():
            sol = uno(x0=start, **_bounds(twin, T))
        cpu = time.process_time() - c0
        stats = uno.stats()
        x = np.array(sol["x"]).ravel()
        rows_uno.append((cpu, int(stats.get("iter_count", -1)), float(x[twin.slack_index]), bool(stats.get("success"))))
    n = len(rows_uno)
    uno_cpu = sum(r[0] for r in rows_uno) / n
    ip_cpu = sum(r[0] for r in rows_ipopt) / n
    ds = max(abs(u[2] - last[T]["s"]) for u, T in zip(rows_uno, Ts[1:]))
    return [
        {
            "name": (
                f"Uno filtersqp (BQPD QPs) on {n} warm least-slack points of hand 2 at 0.25 m "
                f"({', '.join(map(str, Ts[1:]))} s), "
                f"from the neighbour stretched to T: {sum(r[3] for r in rows_uno)} of {n} converged, "
                f"{sum(r[1] for r in rows_uno) / n:.1f} SQP iterations a point against IPOPT's "
                f"{sum(r[1] for r in rows_ipopt) / n:.1f} ({sum(r[3] for r in rows_ipopt)} of {n} converged), "
                f"CPU a point; least slack at most {ds:.2e} N m from the line's"
            ),
            "value": uno_cpu,
            "unit": "s",
            "baseline_name": "IPOPT's CPU a point (the line's warm options and compiled functions)",
            "baseline_value": ip_cpu,
            "ratio": ip_cpu / uno_cpu,
            "goal": "<= 0.15 s a point (the sweep's goal)",
            "met": uno_cpu <= 0.15,
        }
    ]
