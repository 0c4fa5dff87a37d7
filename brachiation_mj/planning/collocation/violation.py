"""Starting guesses and the least envelope violation of a swing at a fixed T.

Where no motor-feasible swing is known at a T, the least envelope slack s reachable there
(:func:`least_violation`) is measured from several starting guesses (:func:`starting_guesses`,
each the envelope free first) and by continuation in T from :data:`CONTINUATION_START`: s <= 0
means a swing inside the envelope exists, with -s N m to spare at its tightest point; s > 0 is
the least violation found. The least-slack problem is the L2 one (:func:`l2_problem`), and a
least-effort solve can start from its solution (:func:`effort_from_least_slack`) or from the
quintic guess (:func:`quintic_effort`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from brachiation_mj.planning.collocation.problem import (
    CollocationProblem,
    problem,
)
from brachiation_mj.planning.collocation.swing_problem import swing_problem
from brachiation_mj.planning.swing_options import (
    SwingOptions,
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
    sp = swing_problem(l2_only(swing_options(options, overrides), "least_violation"))
    return least_violation_of(sp.prob, T, sp.margin, sp.guesses, sp.seed, continuation)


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


def stretched(prob: CollocationProblem, x, T: float) -> np.ndarray:
    """The decision vector ``x`` of a swing of another duration, stretched to last ``T`` (s):
    the same angles at each normalized time, rates times T_x / T, accelerations times
    (T_x / T)^2 (the predictor of a continuation in T)."""
    x = np.array(x, dtype=float)
    n = 3 * prob.M
    r = float(x[3 * n]) / float(T)
    x[n : 2 * n] *= r
    x[2 * n : 3 * n] *= r * r
    x[3 * n] = float(T)
    return x


__all__ = [
    "CONTINUATION_START",
    "T_STEP",
    "effort_from_least_slack",
    "l2_problem",
    "least_violation",
    "least_violation_of",
    "quintic_effort",
    "slack_from",
    "starting_guesses",
    "stretched",
]
