"""Swings at a fixed T: the least effort, and where no motor-feasible swing is found, the
least envelope violation reachable.

At a fixed T (:func:`solve_fixed`) the least effort is solved from the branch of the
least-effort swing with T free, followed to T by continuation, and from a quintic guess (the
envelope free first, :func:`quintic_effort`), and where neither is motor-feasible from several
starting guesses; the best feasible one is the swing. Where none is, the least envelope
violation reachable is measured from several starting guesses and by continuation in T
(:func:`least_violation`), and the swing is the least-violation one, marked infeasible.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

import numpy as np

from brachiation_mj._checks import check_int, check_seed
from brachiation_mj.planning.collocation.problem import (
    CollocationProblem,
    problem,
)
from brachiation_mj.planning.collocation.result import CollocationResult, measure
from brachiation_mj.planning.swing_options import (
    T_SEARCH_RANGE,
    SwingOptions,
    check_dock_time,
    check_knots,
    check_swing_time,
    l2_only,
    swing_options,
)
from brachiation_mj.robot.motor import check_margin

#: Swing time (s) from which the continuation in T starts (a cold start converges there).
CONTINUATION_START: float = 0.65
#: Step (s) of the continuation in T and of the free-T scan.
T_STEP: float = 0.02


def starting_guesses(prob: CollocationProblem, T: float, n: int, seed: int) -> list[tuple[str, np.ndarray]]:
    """``n`` named starting guesses at ``T``: the quintic, sine and cubic blends, then quintic
    blends with smooth random bumps (seeded by ``seed``)."""
    out = [
        ("quintic", prob.initial_guess(T, "quintic")),
        ("sine", prob.initial_guess(T, "sine")),
        ("cubic", prob.initial_guess(T, "cubic")),
    ]
    rng = np.random.default_rng(seed)
    while len(out) < n:
        sub = int(rng.integers(2**31))
        out.append((f"quintic+bumps(seed {sub})", prob.initial_guess(T, "quintic", seed=sub)))
    return out[:n]


def slack_from(prob: CollocationProblem, T: float, x0: np.ndarray, margin: float, free_first: bool):
    """Least-slack solve at T from x0 (first a free-envelope least-effort solve if asked)."""
    if free_first:
        f = prob.solve_nlp((T, T), x0, margin=margin, mode="free")
        if f["success"]:
            x0 = f["x"]
    return prob.solve_nlp((T, T), x0, margin=margin, mode="slack")


def l2_problem(prob: CollocationProblem) -> CollocationProblem:
    """The L2-effort problem of ``prob``'s robot, motor, knots, gap and docking, with clearance
    (``prob`` itself if it is that one): the least-slack solves' problem."""
    return problem(prob.robot, prob.motor, prob.knots, "l2", True, prob.cache_mode, prob.gap, prob.dock_time_s)


def least_violation_of(
    prob: CollocationProblem, T: float, margin: float, guesses: int, seed: int, continuation: bool = True
) -> tuple[float, list[dict[str, Any]], dict[str, Any] | None]:
    """:func:`least_violation` on the L2 problem of ``prob`` (:func:`l2_problem`)."""
    T = check_swing_time(T)
    margin = check_margin(margin)
    prob = l2_problem(prob)
    best, best_sol, records = math.inf, None, []

    def keep(name, sol):
        nonlocal best, best_sol
        records.append({"guess": name, "slack_nm": sol["s"], "status": sol["status"]})
        if sol["success"] and sol["s"] < best:
            best, best_sol = sol["s"], sol

    for name, x in starting_guesses(prob, T, guesses, seed):
        keep(name, slack_from(prob, T, x, margin, True))
    if continuation and abs(T - CONTINUATION_START) > 1e-9:
        sol = slack_from(prob, CONTINUATION_START, prob.initial_guess(CONTINUATION_START), margin, True)
        n = max(1, int(math.ceil(abs(T - CONTINUATION_START) / T_STEP)))
        for Tc in np.linspace(CONTINUATION_START, T, n + 1)[1:]:
            sol = prob.solve_nlp((Tc, Tc), sol["x"], margin=margin, mode="slack")
        keep(f"continuation from T={CONTINUATION_START} s", sol)
    return best, records, best_sol


def least_violation(
    T: float, options: SwingOptions | None = None, *, continuation: bool = True, **overrides: Any
) -> tuple[float, list[dict[str, Any]], dict[str, Any] | None]:
    """The least envelope slack (N m) reachable at swing time ``T``.

    Tried from ``guesses`` starting guesses (each: least effort ignoring the envelope, then
    least slack), and (``continuation``) by continuation in T from :data:`CONTINUATION_START`
    in steps of :data:`T_STEP`. Returns (best slack, one record per attempt, best solution). A
    slack <= 0 means a motor-feasible swing exists with that much torque to spare at its
    tightest point; > 0 is the least violation found. ``options``/``overrides``: the swing's
    :class:`~brachiation_mj.planning.swing_options.SwingOptions` (robot, motor, hand, gap, dock time, margin, knots,
    guesses, seed, solver cache; the L2 problem).
    """
    opts = l2_only(swing_options(options, overrides), "least_violation")
    gap = opts.gap()
    prob = problem(
        gap.planning_robot(opts.robot),
        opts.motor,
        check_knots(opts.knots),
        "l2",
        True,
        opts.solver_cache,
        gap,
        check_dock_time(opts.dock_time_s),
    )
    return least_violation_of(
        prob, T, opts.margin, check_int("guesses", opts.guesses, low=1), check_seed("seed", opts.seed), continuation
    )


def quintic_effort(prob: CollocationProblem, T: float, margin: float, line: bool = False) -> tuple[dict[str, Any], int]:
    """The least-effort swing at ``T`` from the quintic guess, the envelope free first (the
    first step of :func:`~.search.solve` at a fixed T, and of a line's point whose warm solve failed,
    :func:`.sequence.solve_sequence`; there, ``line``: the effort solve with the line's
    iteration limit, :data:`~.problem.LINE_COLD_OPTIONS`). Returns (the NLP solution, IPOPT
    iterations)."""
    free = prob.solve_nlp((T, T), prob.initial_guess(T), margin=margin, mode="free")
    its = free["iterations"]
    sol = prob.as_effort_solution(free, margin)
    if sol is None:
        sol = prob.solve_nlp((T, T), free["x"], margin=margin, mode="effort", warm="line" if line else False)
        its += sol["iterations"]
    return sol, its


def effort_from_least_slack(
    prob: CollocationProblem,
    slack_prob: CollocationProblem,
    T_bounds: tuple[float, float],
    x: np.ndarray,
    margin: float,
) -> tuple[dict[str, Any], dict[str, Any] | None, int]:
    """The least envelope slack over ``T_bounds`` from ``x`` (``slack_prob``, the L2 problem),
    and where that is inside the envelope (s <= 0), the least effort of ``prob`` from it.
    Returns (the least-slack solution, the least-effort one or None, IPOPT iterations)."""
    slack = slack_prob.solve_nlp(T_bounds, x, margin=margin, mode="slack")
    its = slack["iterations"]
    if not (slack["success"] and slack["s"] <= 0.0):
        return slack, None, its
    best = prob.solve_nlp(
        T_bounds, prob.pack(slack["q"], slack["qd"], slack["qdd"], slack["T"]), margin=margin, mode="effort"
    )
    return slack, best, its + best["iterations"]


#: Process-wide least-effort swings with T free (:func:`branch_anchor`), by problem, bars,
#: margin and T range.
_ANCHORS: dict[tuple, dict[str, Any] | None] = {}


def branch_anchor(prob: CollocationProblem, margin: float, T_range: tuple[float, float]) -> dict[str, Any] | None:
    """The least-effort swing with T free over ``T_range`` (the window search's optimum: the
    envelope free first at :data:`CONTINUATION_START`, then least effort, else the least slack
    and least effort from it), kept for the process; None if none converges."""
    key = (prob.cache_key, tuple(prob.bar_params), tuple(prob.q_start), tuple(prob.q_end), margin, tuple(T_range))
    if key not in _ANCHORS:
        lo, hi = T_range
        T0 = min(max(CONTINUATION_START, lo), hi)
        x = prob.initial_guess(T0)
        free = prob.solve_nlp((T0, T0), x, margin=margin, mode="free")
        if free["success"]:
            x = free["x"]
        best: dict[str, Any] | None = prob.solve_nlp((lo, hi), x, margin=margin, mode="effort")
        if best is None or not best["success"]:
            _, best, _ = effort_from_least_slack(prob, l2_problem(prob), (lo, hi), x, margin)
        _ANCHORS[key] = best if best is not None and best["success"] else None
    return _ANCHORS[key]


def stretched(prob: CollocationProblem, x, T: float) -> np.ndarray:
    """The decision vector ``x`` of a swing of another duration, stretched to last ``T`` (s):
    the same angles at each normalized time, rates times T_x / T, accelerations times
    (T_x / T)^2 (the predictor of the continuation in T)."""
    x = np.array(x, dtype=float)
    n = 3 * prob.M
    r = float(x[3 * n]) / float(T)
    x[n : 2 * n] *= r
    x[2 * n : 3 * n] *= r * r
    x[3 * n] = float(T)
    return x


def effort_by_continuation(prob: CollocationProblem, sol: dict[str, Any], T: float, margin: float) -> dict[str, Any]:
    """The least effort at ``T`` followed from the least-effort solution ``sol`` (another T) in
    steps of at most :data:`T_STEP`, each warm from the last (stretched, with its
    multipliers); the last converged step's solution if a step fails (its T is not ``T``)."""
    n = max(1, int(math.ceil(abs(T - sol["T"]) / T_STEP - 1e-9)))
    for Tc in np.linspace(sol["T"], T, n + 1)[1:]:
        Tc = float(T if abs(Tc - T) < 1e-12 else Tc)
        nxt = prob.solve_nlp(
            (Tc, Tc), stretched(prob, sol["x"], Tc), margin=margin, mode="effort", lam=sol["lam"], warm=True
        )
        if not nxt["success"]:
            nxt = prob.solve_nlp((Tc, Tc), stretched(prob, sol["x"], Tc), margin=margin, mode="effort")
        if not nxt["success"]:
            return sol
        sol = nxt
    return sol


def solve_fixed(
    prob: CollocationProblem,
    T: float,
    margin: float,
    guesses: int,
    seed: int,
    note,
    start: float,
    T_range: tuple[float, float] = T_SEARCH_RANGE,
) -> tuple[CollocationResult, dict[str, Any] | None]:
    """The fixed-T path of :func:`~.search.solve` on ``prob`` at ``T`` (s), the least-effort
    motor-feasible swing among these starts (each judged by :func:`~.result.verdict` after
    :func:`~.played.refine`):

    1. the branch of the least-effort swing with T free over ``T_range``
       (:func:`branch_anchor`), followed to ``T`` by continuation (:func:`effort_by_continuation`);
    2. the quintic guess, the envelope free first (:func:`quintic_effort`);
    3. only where neither is feasible: ``guesses`` starting guesses (``seed``;
       :func:`starting_guesses`), each the envelope free first, then least effort.

    Where none is feasible, the multi-start least violation (:func:`least_violation_of`), and
    the least effort from its solution if that is inside the envelope; else the least-violation
    swing, marked infeasible. ``note(message)`` after each stage, ``start`` the
    :func:`time.perf_counter` the wall time counts from. Returns (result, the NLP solution
    behind it (x and multipliers; the least-slack one when infeasible) or None)."""
    attempts: list[dict[str, Any]] = []
    found: list[tuple[CollocationResult, dict[str, Any]]] = []

    def judge(name: str, sol: dict[str, Any] | None) -> None:
        if sol is None:
            return
        attempts.append({"guess": name, "mode": "effort", "status": sol["status"]})
        if sol["success"] and abs(sol["T"] - T) < 1e-12:
            res = measure(prob, sol, margin, 0.0)
            attempts[-1]["feasible"] = res.feasible
            if res.feasible:
                found.append((res, sol))

    anchor = branch_anchor(prob, margin, T_range)
    if anchor is not None:
        judge(
            f"continuation from the least-effort swing (T={anchor['T']:.4f} s)",
            effort_by_continuation(prob, anchor, T, margin),
        )
    judge("quintic, free envelope first", quintic_effort(prob, T, margin)[0])
    if not found:
        for name, x in starting_guesses(prob, T, guesses, seed):
            free = prob.solve_nlp((T, T), x, margin=margin, mode="free")
            x0 = free["x"] if free["success"] else x
            judge(f"{name}, free envelope first", prob.solve_nlp((T, T), x0, margin=margin, mode="effort"))
    if found:
        res, sol = min(found, key=lambda f: f[0].effort_n2m2s)
        return dataclasses.replace(res, wall_time_s=time.perf_counter() - start, attempts=tuple(attempts)), sol
    note(f"T={T:.3f} s: no motor-feasible least-effort swing; measuring the least violation")
    viol, records, best = least_violation_of(prob, T, margin, guesses, seed)
    attempts += [dict(r, mode="slack") for r in records]
    if best is not None and viol <= 0.0:
        # inside at the points: polish least effort from the least-slack point
        x0 = prob.pack(best["q"], best["qd"], best["qdd"], T)
        sol = prob.solve_nlp((T, T), x0, margin=margin, mode="effort")
        attempts.append({"guess": "least-slack solution", "mode": "effort", "status": sol["status"]})
        if sol["success"]:
            res = measure(prob, sol, margin, time.perf_counter() - start, attempts=tuple(attempts))
            if res.feasible:
                return res, sol
    if best is None:
        sol = prob.solve_nlp((T, T), prob.initial_guess(T), margin=margin, mode="slack")
        return measure(prob, sol, margin, time.perf_counter() - start, attempts=tuple(attempts)), None
    res = measure(
        l2_problem(prob),
        best,
        margin,
        time.perf_counter() - start,
        least_violation_nm=float(viol) if math.isfinite(viol) else None,
        attempts=tuple(attempts),
    )
    return res, best


__all__ = [
    "CONTINUATION_START",
    "T_STEP",
    "branch_anchor",
    "effort_by_continuation",
    "stretched",
    "effort_from_least_slack",
    "l2_problem",
    "least_violation",
    "least_violation_of",
    "quintic_effort",
    "slack_from",
    "solve_fixed",
    "starting_guesses",
]
