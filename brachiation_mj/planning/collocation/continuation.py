"""Swings found by continuation from a solved swing: across a neighbouring gap, and in T.

:func:`solve_near` solves a gap's least effort with T free from a swing of the same hand across
a neighbouring gap (two solves instead of the window search); :func:`solve_by_continuation`
moves the bars there in steps, each solve warm from the last, where one jump leaves the
branch; both save the swing at whole DT steps (:func:`finish_on_dt_grid`).
:func:`violation_by_continuation` follows a solved swing's branch of least-slack solutions in T.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from brachiation_mj.checks import Progress, check_int, check_positive, check_T_range
from brachiation_mj.errors import ParameterError
from brachiation_mj.planning.collocation.problem import (
    CollocationProblem,
    problem,
)
from brachiation_mj.planning.collocation.result import (
    ENVELOPE_TOL,
    CollocationResult,
    ScanPoint,
    measure,
)
from brachiation_mj.planning.collocation.swing_problem import swing_problem
from brachiation_mj.planning.gaps import SwingGap, swing_gap
from brachiation_mj.planning.swing_options import (
    DOCK_TIME_S,
    SwingOptions,
    check_dock_time,
    check_knots,
    check_swing_time,
    l2_only,
    progress_notes,
    swing_options,
)
from brachiation_mj.planning.trajectory import Trajectory
from brachiation_mj.robot.motor import check_margin
from brachiation_mj.robot.params import DT

#: Margins (fractions of the envelope) with which :func:`finish_on_dt_grid` solves a swing
#: again that is inside the envelope at the collocation points but not between them (the
#: DT-resampled swing).
POLISH_MARGINS: tuple[float, ...] = (0.01, 0.03)
#: Steps of :func:`solve_by_continuation` from the start's gap to the target, and the most
#: solves it makes (a failed step is halved).
GAP_STEPS: int = 4
GAP_MAX_SOLVES: int = 10


def guess_from(prob: CollocationProblem, trajectory: Trajectory) -> np.ndarray:
    """A decision vector for ``prob`` from a solved swing of the same hand across another gap:
    the swing's (theta, theta', theta'') at the collocation points (its Hermite-Simpson
    resampling interpolated), plus a quintic blend of the change in the boundary postures, so
    that the guess starts and ends exactly in ``prob``'s postures, at rest."""
    T = float(trajectory.T)
    tau = prob.tau
    t_pts = tau * T
    tr = trajectory
    q, qd, qdd = (
        np.stack([np.interp(t_pts, tr.t, arr[:, i]) for i in range(3)], axis=-1) for arr in (tr.q, tr.qd, tr.qdd)
    )
    b, db, ddb = (
        10 * tau**3 - 15 * tau**4 + 6 * tau**5,
        30 * tau**2 - 60 * tau**3 + 30 * tau**4,
        60 * tau - 180 * tau**2 + 120 * tau**3,
    )
    d0, d1 = prob.q_start - tr.q[0], prob.q_end - tr.q[-1]
    q = q + (1.0 - b)[:, None] * d0 + b[:, None] * d1
    qd = qd + (db[:, None] * (d1 - d0)) / T
    qdd = qdd + (ddb[:, None] * (d1 - d0)) / T**2
    return prob.pack(q, qd, qdd, T)


def solve_near(start: Trajectory, options: SwingOptions | None = None, **overrides: Any) -> CollocationResult | None:
    """The least-effort swing across a gap, found from a solved swing of the same hand across
    a neighbouring gap (``start``, e.g. the regular ladder's least-effort swing): the gap's
    problem (the same built solver: only the bars and the boundary postures differ) solved
    with T free over ``T_range`` from ``start`` (:func:`guess_from`), then at that T rounded to
    whole DT steps, warm-started. The local optimum next to ``start``'s, in two solves instead
    of ``solve(T="auto")``'s window search (no window is measured). None if either solve fails
    or the swing is not motor-feasible (then ``solve(T="auto")`` is the way). ``options`` and
    ``overrides``: the target gap's
    :class:`~brachiation_mj.planning.swing_options.SwingOptions` (the L2 problem; ``seed``
    and ``guesses`` are not used)."""
    t0 = time.perf_counter()
    opts = l2_only(swing_options(options, overrides), "solve_near")
    margin = check_margin(opts.margin)
    gap = opts.gap()
    plan_robot = gap.planning_robot(opts.robot)
    if start.robot != plan_robot:
        raise ParameterError(f"start was planned for another robot than hand {gap.hand}'s view")
    lo, hi = check_T_range(opts.T_range)
    prob = swing_problem(opts).prob
    best = prob.solve_nlp((lo, hi), guess_from(prob, start), margin=margin, mode="effort")
    if not best["success"]:
        return None
    return finish_on_dt_grid(prob, best, margin, (lo, hi), t0)


def finish_on_dt_grid(
    prob: CollocationProblem, best: dict[str, Any], margin: float, T_range: tuple[float, float], t0: float
) -> CollocationResult | None:
    """The least-effort swing with T free (``best``, converged) saved at its T rounded to whole
    DT steps inside ``T_range`` (warm-started), measured; None unless motor-feasible. A swing
    inside the envelope at the collocation points whose DT-resampled swing overshoots it (by
    its samples outside the envelope: the interpolants between points of an active
    bound) is solved again with each margin of :data:`POLISH_MARGINS` in turn (warm), keeping
    the first that is motor-feasible as any swing is judged, on the envelope asked for
    (``margin``) at the points and on the DT grid; its ``attempts`` name the margin solved with."""
    lo, hi = T_range
    T_star = float(best["T"])
    T_fixed = min(max(round(T_star / DT) * DT, math.ceil(lo / DT - 1e-9) * DT), math.floor(hi / DT + 1e-9) * DT)
    T_fixed = round(T_fixed, 12)
    T_lo, T_hi = math.ceil(lo / DT - 1e-9) * DT, math.floor(hi / DT + 1e-9) * DT
    for T_try in (T_fixed, T_fixed + DT, T_fixed - DT):  # the nearest DT step first
        if not (T_lo - 1e-9 <= T_try <= T_hi + 1e-9):
            continue
        T_try = round(T_try, 12)
        final = prob.solve_nlp((T_try, T_try), best["x"], margin=margin, mode="effort", lam=best["lam"], warm=True)
        if not final["success"]:  # a warm start that fails (at its iteration limit): once more, cold
            final = prob.solve_nlp((T_try, T_try), best["x"], margin=margin, mode="effort")
        if final["success"]:
            T_fixed = T_try
            break
    if not final["success"]:
        return None
    res = measure(prob, final, margin, time.perf_counter() - t0, least_effort_T_s=T_star)
    if res.feasible or res.envelope_margin_min_nm_points < -ENVELOPE_TOL:
        return res if res.feasible else None
    for m in POLISH_MARGINS:  # inside at the points, outside between them: keep a margin
        if m <= margin:
            continue
        sol = prob.solve_nlp((T_fixed, T_fixed), final["x"], margin=m, mode="effort", lam=final["lam"], warm=True)
        if not sol["success"]:
            sol = prob.solve_nlp((T_fixed, T_fixed), final["x"], margin=m, mode="effort")
        if sol["success"]:  # measured (and judged) on the envelope asked for, as any swing
            res = measure(
                prob,
                sol,
                margin,
                time.perf_counter() - t0,
                least_effort_T_s=T_star,
                attempts=({"polish_margin": m, "status": sol["status"]},),
            )
            if res.feasible:
                return res
    return None


def posture_shift(prob: CollocationProblem, x: np.ndarray, q_start: np.ndarray, q_end: np.ndarray) -> np.ndarray:
    """A decision vector of another gap's problem (postures ``q_start``, ``q_end``) moved to
    ``prob``'s postures by the quintic blend of :func:`guess_from` (at rest at both ends)."""
    sol = prob.unpack(x)
    T, tau = sol["T"], prob.tau
    b, db, ddb = (
        10 * tau**3 - 15 * tau**4 + 6 * tau**5,
        30 * tau**2 - 60 * tau**3 + 30 * tau**4,
        60 * tau - 180 * tau**2 + 120 * tau**3,
    )
    d0, d1 = prob.q_start - q_start, prob.q_end - q_end
    q = sol["q"] + (1.0 - b)[:, None] * d0 + b[:, None] * d1
    qd = sol["qd"] + (db[:, None] * (d1 - d0)) / T
    qdd = sol["qdd"] + (ddb[:, None] * (d1 - d0)) / T**2
    return prob.pack(q, qd, qdd, T)


def solve_by_continuation(
    start: Trajectory,
    options: SwingOptions | None = None,
    *,
    steps: int = GAP_STEPS,
    max_solves: int = GAP_MAX_SOLVES,
    **overrides: Any,
) -> CollocationResult | None:
    """:func:`solve_near` by continuation in the gap's geometry: the bars moved from ``start``'s
    gap (its metadata) to the target in ``steps`` equal steps of the spacings, heights and tilts, the
    least effort with T free solved at each from the previous step's solution (its postures
    moved by a quintic blend), a step whose solve fails halved (at most ``max_solves`` solves
    in all: bounded time). Where a direct jump from the regular swing leaves the branch (IPOPT
    at its iteration limit), the small steps follow it. The last step as :func:`solve_near`
    saves it (T rounded to DT, a margin where the resampled swing overshoots). None where a
    step cannot be made or the swing is not motor-feasible. ``options`` and ``overrides`` as
    :func:`solve_near`'s."""
    t0 = time.perf_counter()
    opts = l2_only(swing_options(options, overrides), "solve_by_continuation")
    margin = check_margin(opts.margin)
    steps = check_int("steps", steps, low=1)
    max_solves = check_int("max_solves", max_solves, low=1)
    robot, motor, solver_cache = opts.robot, opts.motor, opts.solver_cache
    target = opts.gap()
    plan_robot = target.planning_robot(robot)
    if start.robot != plan_robot:
        raise ParameterError(f"start was planned for another robot than hand {target.hand}'s view")
    origin = gap_of(start) or swing_gap(2, None, 0.0, start.robot)
    if origin.hand != target.hand:
        raise ParameterError(f"start is a swing of hand {origin.hand}, not of hand {target.hand}")
    lo, hi = check_T_range(opts.T_range)
    knots, dock_time_s = check_knots(opts.knots), check_dock_time(opts.dock_time_s)
    a0, a1 = (
        np.array(
            [g.spacing_rear_m, g.spacing_front_m, g.height_rear_m, g.height_front_m, g.tilt_start_rad, g.tilt_end_rad]
        )
        for g in (origin, target)
    )

    def prob_at(f: float) -> CollocationProblem:
        v = a1 if f >= 1.0 else a0 + f * (a1 - a0)
        gap = target if f >= 1.0 else swing_gap(target.hand, (v[0], v[1]), (v[2], v[3]), robot, (v[4], v[5]))
        return problem(plan_robot, motor, knots, "l2", True, solver_cache, gap, dock_time_s)

    done, step, solves = 0.0, 1.0 / steps, 0
    prob = prob_at(0.0)
    prev = None
    x = guess_from(prob, start)
    q_start, q_end = prob.q_start, prob.q_end
    while done < 1.0 - 1e-12:
        if solves >= max_solves:
            return None
        f = min(1.0, done + step)
        prob = prob_at(f)
        sol = prob.solve_nlp((lo, hi), posture_shift(prob, x, q_start, q_end), margin=margin, mode="effort")
        solves += 1
        if not sol["success"]:
            step *= 0.5
            continue
        done, x, prev = f, sol["x"], sol
        q_start, q_end = prob.q_start, prob.q_end
    assert prev is not None  # the loop ends on a successful solve
    return finish_on_dt_grid(prob, prev, margin, (lo, hi), t0)


def gap_of(trajectory: Trajectory) -> SwingGap | None:
    """The :class:`SwingGap` a trajectory was planned for (its metadata), or None if it does
    not say (then the default gap of hand 2)."""
    g = trajectory.info.get("gap")
    if not g:
        return None
    return SwingGap(
        int(g["hand"]),
        float(g["spacing_rear_m"]),
        float(g["spacing_front_m"]),
        float(g["height_rear_m"]),
        float(g["height_front_m"]),
        float(g.get("tilt_start_rad", 0.0)),
        float(g.get("tilt_end_rad", 0.0)),
    )


def violation_by_continuation(
    start: CollocationResult,
    T_target: float,
    *,
    step: float = 0.006,
    margin: float = 0.0,
    progress: Progress | None = None,
) -> tuple[float, tuple[ScanPoint, ...]]:
    """The least envelope slack (N m) at ``T_target``, reached by continuation from ``start``.

    From a solved swing (e.g. the least-effort one), T is moved to ``T_target`` in steps of
    about ``step`` s, each least-slack solve warm-started from the previous one: the branch
    of solutions that is motor-feasible inside the window is followed out of it. Returns the
    slack at ``T_target`` (> 0: violation; inf if a solve failed) and every point on the way.
    A complement to :func:`least_violation`'s cold starts.
    """
    T_target = check_swing_time(T_target)
    step = check_positive("step", step)
    margin = check_margin(margin)
    note = progress_notes(progress)
    info = start.trajectory.info
    prob = problem(
        start.trajectory.robot,
        start.trajectory.motor,
        start.knots,
        "l2",
        True,
        gap=gap_of(start.trajectory),
        dock_time_s=float(info.get("dock_time_s", DOCK_TIME_S)),
    )
    n = max(1, int(math.ceil(abs(T_target - start.T) / step)))
    Ts = [round(start.T + (T_target - start.T) * (k + 1) / n, 9) for k in range(n)]
    Ts[-1] = T_target
    tr = start.trajectory
    # the start's collocation points, sampled back from the resampled trajectory
    tau = prob.tau
    t_pts = tau * start.T
    q = np.stack([np.interp(t_pts, tr.t, tr.q[:, i]) for i in range(3)], axis=-1)
    qd = np.stack([np.interp(t_pts, tr.t, tr.qd[:, i]) for i in range(3)], axis=-1)
    qdd = np.stack([np.interp(t_pts, tr.t, tr.qdd[:, i]) for i in range(3)], axis=-1)
    x = prob.pack(q, qd, qdd, start.T)
    lam = None
    path = []
    value = math.inf
    for T in Ts:
        sol = prob.solve_nlp((T, T), x, margin=margin, mode="slack", lam=lam, warm=lam is not None)
        if not sol["success"] and lam is not None:  # a failed warm solve is retried cold
            sol = prob.solve_nlp((T, T), x, margin=margin, mode="slack")
        value = float(sol["s"]) if sol["success"] else math.inf
        path.append(ScanPoint(float(T), value, sol["status"]))
        note(f"T={T:.3f} s: least envelope slack {sol['s']:+.4f} N m ({sol['status']})")
        if sol["success"]:
            x, lam = sol["x"], sol["lam"]
    return value, tuple(path)


__all__ = [
    "GAP_MAX_SOLVES",
    "GAP_STEPS",
    "POLISH_MARGINS",
    "finish_on_dt_grid",
    "gap_of",
    "guess_from",
    "posture_shift",
    "solve_by_continuation",
    "solve_near",
    "violation_by_continuation",
]
