"""The public entry points: a swing at fixed T, the least-effort T and its feasible window.

Fixed T: solved from a quintic guess; if IPOPT fails or the envelope cannot be met, the least
envelope violation reachable is measured from several starting guesses. ``T="auto"``: least
effort with T free, then a warm-started continuation of the least envelope slack in T both
ways from it and a safeguarded secant on each edge of the feasible window. Every figure of a
:class:`CollocationResult` is measured on the DT-resampled trajectory
(:mod:`.resample`) with :mod:`brachiation_mj.planning.metrics`, except
``envelope_margin_min_nm_points`` and ``least_violation_nm``, which are at the 2N + 1
collocation points the NLP constrains (see :class:`CollocationResult`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from brachiation_mj._checks import (
    Progress,
    check_choice,
    check_int,
    check_positive,
    check_seed,
    check_T_range,
    report,
)
from brachiation_mj.errors import ParameterError
from brachiation_mj.planning import metrics
from brachiation_mj.planning.collocation.clearance import HOOK_WINDOW_FRACTION, clearance
from brachiation_mj.planning.collocation.problem import (
    DEFAULT_KNOTS,
    DOCK_TIME_S,
    check_dock_time,
    OBJECTIVES,
    CollocationProblem,
    Objective,
    check_knots,
    problem,
)
from brachiation_mj.planning.collocation.resample import resample
from brachiation_mj.planning.gaps import SwingGap, describe, swing_gap
from brachiation_mj.planning.trajectory import Trajectory
from brachiation_mj.robot import dynamics
from brachiation_mj.robot.motor import check_margin
from brachiation_mj.robot.params import (
    DT,
    PAPER_MOTOR,
    PAPER_ROBOT,
    SWING_TIME,
    MotorParams,
    RobotParams,
)

#: Range of swing times (s) searched by ``solve(T="auto")``.
T_SEARCH_RANGE: tuple[float, float] = (0.30, 1.40)
#: Tolerance (s) on the edges of the feasible window.
WINDOW_TOL: float = 0.002
#: Envelope violation (N m) at the collocation points below which a solution is inside.
ENVELOPE_TOL: float = 1e-6
#: Envelope violation (N m) allowed between collocation points on the DT-resampled swing
#: (the interpolants may overshoot an active bound slightly; 0.3 % of the stall torque).
RESAMPLED_ENVELOPE_TOL: float = 0.005
#: Swing time (s) from which the continuation in T starts (a cold start converges there).
CONTINUATION_START: float = 0.65
#: Step (s) of the continuation in T and of the free-T scan.
T_STEP: float = 0.02
#: Margins (fractions of the envelope) with which :func:`_finish` solves a swing again that is
#: inside the envelope at the collocation points but not between them (the DT-resampled swing).
POLISH_MARGINS: tuple[float, ...] = (0.01, 0.03)
#: Steps of :func:`solve_by_continuation` from the start's gap to the target, and the most
#: solves it makes (a failed step is halved).
GAP_STEPS: int = 4
GAP_MAX_SOLVES: int = 10


def check_swing_time(T, dt: float = DT) -> float:
    """``T`` (s) as a float (rounded to 1e-12 s): any finite T > 0 (ParameterError naming it
    otherwise). A T off the ``dt`` grid is solved as well; its saved trajectory is then sampled
    at the uniform step T / ceil(T / dt) (:func:`.resample.resample`)."""
    try:
        value = float(T)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"T must be a number of seconds, got {T!r}") from exc
    if not (math.isfinite(value) and value > 0.0):
        raise ParameterError(f"T must be a finite number > 0 s, got {T!r}")
    n = round(value / dt)
    if n >= 1 and abs(n * dt - value) <= 1e-9 * max(1.0, n * dt):
        return round(n * dt, 12)  # on the grid: exactly its whole number of steps
    return round(value, 12)


#: The name the sequence and the cache use.
_swing_time = check_swing_time


def _notes(progress: Progress | None):
    """A ``note(message)`` that reports stage after stage to ``progress`` (total unknown)."""
    done = 0

    def note(message: str) -> None:
        nonlocal done
        done += 1
        report(progress, done, None, message)

    return note


@dataclass(frozen=True)
class ScanPoint:
    """One swing time of the free-T search: the least envelope slack reachable (N m)."""

    T: float  # s
    slack_nm: float  # <= 0: motor-feasible with -slack N m to spare; > 0: least violation
    status: str

    def to_dict(self) -> dict[str, Any]:
        return {"T": self.T, "slack_nm": self.slack_nm, "status": self.status}


@dataclass(frozen=True)
class CollocationResult:
    """A solved swing. Figures are measured on the saved (DT-resampled) trajectory, except
    ``envelope_margin_min_nm_points`` and ``least_violation_nm``: at the collocation points.

    ``envelope_margin_min_nm`` is the least distance inside the *full* motor envelope (no
    margin) over the DT samples; ``least_violation_nm`` (infeasible only) is the least slack
    s on the *margined* envelope at the 2N + 1 collocation points. The two differ by the
    interpolants' overshoot between points (and by ``margin`` times the stall torque).
    """

    trajectory: Trajectory
    feasible: bool
    T: float  # s
    effort_n2m2s: float  # integral of U2^2 + U3^2 (N^2 m^2 s)
    effort_l1_nms: float  # integral of |U2| + |U3| (N m s)
    envelope_margin_min_nm: float  # least distance inside the full motor envelope, DT grid (N m)
    envelope_margin_min_nm_points: float  # the same on the margined envelope, collocation points
    theta1_end_error_rad: float
    end_velocity_max_abs_rad_s: float
    clearance_min_m: float
    passive_residual_max_nm: float
    status: str
    success: bool
    iterations: int
    wall_time_s: float
    margin: float  # fraction of the envelope kept free
    objective: str
    knots: int
    least_violation_nm: float | None = None  # when infeasible: the least envelope slack reachable
    window_s: tuple[float, float] | None = None  # T="auto": feasible swing times (s)
    least_effort_T_s: float | None = None
    scan: tuple[ScanPoint, ...] = ()
    attempts: tuple[dict[str, Any], ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """Every figure, JSON-ready (no trajectory arrays). Keys as in earlier releases:
        ``effort``, ``effort_l1``, ``end_velocity_max_abs``, ``window``, ``least_effort_T``
        are the attributes ``effort_n2m2s``, ``effort_l1_nms``, ``end_velocity_max_abs_rad_s``,
        ``window_s``, ``least_effort_T_s``."""
        return {
            "feasible": self.feasible,
            "T": self.T,
            "effort": self.effort_n2m2s,
            "effort_l1": self.effort_l1_nms,
            "envelope_margin_min_nm": self.envelope_margin_min_nm,
            "envelope_margin_min_nm_points": self.envelope_margin_min_nm_points,
            "theta1_end_error_rad": self.theta1_end_error_rad,
            "end_velocity_max_abs": self.end_velocity_max_abs_rad_s,
            "clearance_min_m": self.clearance_min_m,
            "passive_residual_max_nm": self.passive_residual_max_nm,
            "status": self.status,
            "success": self.success,
            "iterations": self.iterations,
            "wall_time_s": self.wall_time_s,
            "margin": self.margin,
            "objective": self.objective,
            "knots": self.knots,
            "least_violation_nm": self.least_violation_nm,
            "window": list(self.window_s) if self.window_s else None,
            "least_effort_T": self.least_effort_T_s,
            "scan": [p.to_dict() for p in self.scan],
            "attempts": list(self.attempts),
        }

    def summary(self) -> dict[str, Any]:
        """The figures ``brachiation-mj find --json`` prints (E1, E2 by
        :func:`brachiation_mj.planning.metrics.score` on the saved trajectory)."""
        e1, e2 = metrics.score(self.trajectory)
        return {
            "method": "collocation",
            "T": self.T,
            "feasible": self.feasible,
            "theta1_end_error_rad": self.theta1_end_error_rad,
            "end_velocity_max_abs": self.end_velocity_max_abs_rad_s,
            "envelope_margin_min_nm": self.envelope_margin_min_nm,
            "effort": self.effort_n2m2s,
            "E1": e1,
            "E2": e2,
            "wall_time_s": self.wall_time_s,
            "status": self.status,
            "least_violation_nm": self.least_violation_nm,
            "window": list(self.window_s) if self.window_s else None,
            "least_effort_T": self.least_effort_T_s,
            "clearance_min_m": self.clearance_min_m,
            "hand": self.trajectory.info.get("hand", 2),
            "gap": self.trajectory.info.get("gap"),
            "dock_time_s": self.trajectory.info.get("dock_time_s"),
        }


def _guesses(prob: CollocationProblem, T: float, n: int, seed: int) -> list[tuple[str, np.ndarray]]:
    out = [("quintic", prob.initial_guess(T, "quintic")),
           ("sine", prob.initial_guess(T, "sine")),
           ("cubic", prob.initial_guess(T, "cubic"))]
    rng = np.random.default_rng(seed)
    while len(out) < n:
        sub = int(rng.integers(2**31))
        out.append((f"quintic+bumps(seed {sub})", prob.initial_guess(T, "quintic", seed=sub)))
    return out[:n]


def _slack_from(prob: CollocationProblem, T: float, x0: np.ndarray, margin: float, free_first: bool):
    """Least-slack solve at T from x0 (first a free-envelope least-effort solve if asked)."""
    if free_first:
        f = prob.solve_nlp((T, T), x0, margin=margin, mode="free")
        if f["success"]:
            x0 = f["x"]
    return prob.solve_nlp((T, T), x0, margin=margin, mode="slack")


def _result(prob: CollocationProblem, sol: dict[str, Any], margin: float, wall: float,
            **extra: Any) -> CollocationResult:
    robot, motor = prob.robot, prob.motor
    T = sol["T"]
    t, q, qd, qdd, u = resample(sol["q"], sol["qd"], sol["qdd"], T, DT, robot)
    residual = dynamics.inverse_dynamics(q, qd, qdd, robot)[:, 0]
    env = metrics.envelope_margins(u, qd[:, 1:], motor)
    env_margined = metrics.envelope_margins(u, qd[:, 1:], motor, margin)
    effort = metrics.effort(t, u)
    effort_l1 = metrics.effort_l1(t, u)
    gap = clearance(q, robot, t, T, gap=prob.gap)
    # knots and midpoints: the points the NLP constrains
    u_pts = np.array(prob._u_fn(sol["x"]))[1:].T
    env_pts = metrics.envelope_margins(u_pts, sol["qd"][:, 1:], motor, margin)
    feasible = bool(sol["success"] and env_pts.min() >= -ENVELOPE_TOL
                    and env_margined.min() >= -RESAMPLED_ENVELOPE_TOL)
    info = {
        "T": T,
        "knots": prob.knots,
        "objective": prob.objective,
        "margin": margin,
        "solver_status": sol["status"],
        "iterations": sol["iterations"],
        "effort_collocation": sol["effort_l2"],
        "envelope_margin_min_nm_knots": float(env_pts.min()),
        "hook_window_s": HOOK_WINDOW_FRACTION * T,
        "interpolation": "hermite-simpson",
        "dock_time_s": prob.dock_time_s,
        "hand": prob.gap.hand,
        "gap": describe(prob.gap, prob.gap.planning_robot(robot)),
    }
    for key, name in (("least_violation_nm", "least_violation_nm"), ("window_s", "window"),
                      ("least_effort_T_s", "least_effort_T")):
        if extra.get(key) is not None:
            info[name] = extra[key]
    traj = Trajectory(t, q, qd, qdd, u, method="collocation", robot=robot, motor=motor,
                      status=sol["status"], info=info)
    return CollocationResult(
        trajectory=traj,
        feasible=feasible,
        T=T,
        effort_n2m2s=effort,
        effort_l1_nms=effort_l1,
        envelope_margin_min_nm=float(env.min()),
        envelope_margin_min_nm_points=float(env_pts.min()),
        theta1_end_error_rad=float(abs(q[-1, 0] - prob.q_end[0])),
        end_velocity_max_abs_rad_s=float(np.max(np.abs(qd[-1]))),
        clearance_min_m=float(gap.min()),
        passive_residual_max_nm=float(np.max(np.abs(residual))),
        status=sol["status"],
        success=sol["success"],
        iterations=sol["iterations"],
        wall_time_s=wall,
        margin=margin,
        objective=prob.objective,
        knots=prob.knots,
        **extra,
    )


def least_violation(
    T: float,
    *,
    robot: RobotParams = PAPER_ROBOT,
    motor: MotorParams = PAPER_MOTOR,
    margin: float = 0.0,
    knots: int = DEFAULT_KNOTS,
    guesses: int = 4,
    seed: int = 0,
    continuation: bool = True,
    solver_cache: str = "auto",
    gap: SwingGap | None = None,
    dock_time_s: float = DOCK_TIME_S,
) -> tuple[float, list[dict[str, Any]], dict[str, Any] | None]:
    """The least envelope slack (N m) reachable at swing time ``T``.

    Tried from ``guesses`` starting guesses (each: least effort ignoring the envelope, then
    least slack), and by continuation in T from :data:`CONTINUATION_START` in steps of
    :data:`T_STEP`. Returns (best slack, one record per attempt, best solution). A slack
    <= 0 means a motor-feasible swing exists with that much torque to spare at its
    tightest point; > 0 is the least violation found. ``robot`` is the planning robot
    (mirrored for hand 1) and ``gap`` the swing's :class:`~brachiation_mj.planning.gaps.SwingGap`.
    """
    T = _swing_time(T)
    margin = check_margin(margin)
    prob = problem(robot, motor, knots, "l2", True, solver_cache, gap, dock_time_s)
    best, best_sol, records = math.inf, None, []

    def keep(name, sol):
        nonlocal best, best_sol
        records.append({"guess": name, "slack_nm": sol["s"], "status": sol["status"]})
        if sol["success"] and sol["s"] < best:
            best, best_sol = sol["s"], sol

    for name, x in _guesses(prob, T, guesses, seed):
        keep(name, _slack_from(prob, T, x, margin, True))
    if continuation and abs(T - CONTINUATION_START) > 1e-9:
        sol = _slack_from(prob, CONTINUATION_START, prob.initial_guess(CONTINUATION_START), margin, True)
        n = max(1, int(math.ceil(abs(T - CONTINUATION_START) / T_STEP)))
        for Tc in np.linspace(CONTINUATION_START, T, n + 1)[1:]:
            sol = prob.solve_nlp((Tc, Tc), sol["x"], margin=margin, mode="slack")
        keep(f"continuation from T={CONTINUATION_START} s", sol)
    return best, records, best_sol


def solve(
    T: float | str = SWING_TIME,
    *,
    robot: RobotParams = PAPER_ROBOT,
    motor: MotorParams = PAPER_MOTOR,
    margin: float = 0.0,
    knots: int = DEFAULT_KNOTS,
    objective: Objective = "l2",
    seed: int = 0,
    guesses: int = 4,
    T_range: tuple[float, float] = T_SEARCH_RANGE,
    progress: Progress | None = None,
    solver_cache: str = "auto",
    hand: int = 2,
    spacing: float | tuple[float, float] | None = None,
    height: float | tuple[float, float] = 0.0,
    tilt: float | tuple[float, float] = 0.0,
    dock_time_s: float = DOCK_TIME_S,
) -> CollocationResult:
    """The least-effort motor-feasible swing at ``T`` (s), or with ``T="auto"`` the least-effort T.

    ``hand`` 2 (the paper's swing, link 1 holds) or 1 (the mirrored robot, link 2 holds: the
    result's trajectory is in ``robot.mirrored()``'s angles, its metadata says so);
    ``spacing`` (m) the distance to the rear and front bars (a number or (rear, front); None:
    the ladder's X0 = 2 l1 sin 25 deg), ``height`` (m) theirs above the holding bar, ``tilt``
    (rad) the body's turn from the vertical at (start, end); postures from
    :mod:`brachiation_mj.planning.gaps`. ``dock_time_s``: the docking phase (hand slower
    than 0.1 m/s) of a 0.7 s swing, scaled with T (0: no docking).

    Fixed T: solved from a quintic guess; if IPOPT fails or the envelope cannot be met, the
    least envelope violation reachable is measured from ``guesses`` starting guesses (seeded
    by ``seed``) and the result is marked infeasible (its trajectory is the least-violation
    swing). ``T="auto"``: the least effort with T free over ``T_range``, then a warm-started
    continuation of the least slack in T both ways from it and a safeguarded secant on each of
    the window's edges (to :data:`WINDOW_TOL`); the optimum's T is rounded to whole DT steps
    (inside the window) and solved once more at that T. At a fixed T whose least-effort swing
    ignoring the envelope is already inside it, that swing is the result (no second solve).
    ``progress(done, total, what)`` (:class:`brachiation_mj._checks.Progress`) is called
    after each stage of the window search and of the multi-start least violation, with the
    number of stages done (total unknown: None) and a message; a fixed-T solve whose swing is
    found by its first solves reports none.
    ``solver_cache`` is ``"auto"`` (the default: ``"build"`` where a C compiler is found, else
    ``"load"``), ``"load"`` (a compiled solver from :mod:`.cache` if there is one), ``"build"``
    (compile and keep one on a miss) or ``"off"``; the result does not depend on it.
    """
    start = time.perf_counter()
    margin = check_margin(margin)
    knots = check_knots(knots)
    objective = check_choice("objective", objective, OBJECTIVES)
    seed = check_seed("seed", seed)
    guesses = check_int("guesses", guesses, low=1)
    dock_time_s = check_dock_time(dock_time_s)
    gap = swing_gap(hand, spacing, height, robot, tilt)
    robot = gap.planning_robot(robot)
    note = _notes(progress)
    prob = problem(robot, motor, knots, objective, True, solver_cache, gap, dock_time_s)
    if isinstance(T, str) and T.strip().lower() == "auto":
        return _solve_auto(prob, margin, seed, guesses, T_range, note, start)
    T = _swing_time(T)
    return _solve_fixed(prob, T, margin, guesses, seed, note, start)[0]


def _quintic_effort(prob: CollocationProblem, T: float, margin: float,
                    line: bool = False) -> tuple[dict[str, Any], int]:
    """The least-effort swing at ``T`` from the quintic guess, the envelope free first (the
    first step of :func:`solve` at a fixed T, and of a line's point whose warm solve failed,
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


def _effort_from_least_slack(prob: CollocationProblem, slack_prob: CollocationProblem,
                             T_bounds: tuple[float, float], x: np.ndarray,
                             margin: float) -> tuple[dict[str, Any], dict[str, Any] | None, int]:
    """The least envelope slack over ``T_bounds`` from ``x`` (``slack_prob``, the L2 problem),
    and where that is inside the envelope (s <= 0), the least effort of ``prob`` from it.
    Returns (the least-slack solution, the least-effort one or None, IPOPT iterations)."""
    slack = slack_prob.solve_nlp(T_bounds, x, margin=margin, mode="slack")
    its = slack["iterations"]
    if not (slack["success"] and slack["s"] <= 0.0):
        return slack, None, its
    best = prob.solve_nlp(T_bounds, prob.pack(slack["q"], slack["qd"], slack["qdd"], slack["T"]),
                          margin=margin, mode="effort")
    return slack, best, its + best["iterations"]


def _solve_fixed(prob: CollocationProblem, T: float, margin: float, guesses: int, seed: int, note,
                 start: float) -> tuple[CollocationResult, dict[str, Any] | None]:
    """The fixed-T path of :func:`solve`: (result, the NLP solution behind it (x and
    multipliers; the least-slack one when infeasible) or None)."""
    robot, motor, knots, solver_cache = prob.robot, prob.motor, prob.knots, prob.cache_mode
    gap, dock_time_s = prob.gap, prob.dock_time_s
    sol, _ = _quintic_effort(prob, T, margin)
    attempts = [{"guess": "quintic, free envelope first", "mode": "effort", "status": sol["status"]}]
    if sol["success"]:
        return _result(prob, sol, margin, time.perf_counter() - start, attempts=tuple(attempts)), sol
    note(f"T={T:.3f} s: no least-effort solution from the quintic guess; measuring the least violation")
    viol, records, best = least_violation(T, robot=robot, motor=motor, margin=margin, knots=knots,
                                          guesses=guesses, seed=seed, solver_cache=solver_cache,
                                          gap=gap, dock_time_s=dock_time_s)
    attempts += [dict(r, mode="slack") for r in records]
    if best is not None and viol <= 0.0:
        # feasible after all: polish least effort from the feasible point
        x0 = prob.pack(best["q"], best["qd"], best["qdd"], T)
        sol = prob.solve_nlp((T, T), x0, margin=margin, mode="effort")
        attempts.append({"guess": "least-slack solution", "mode": "effort", "status": sol["status"]})
        if sol["success"]:
            return _result(prob, sol, margin, time.perf_counter() - start, attempts=tuple(attempts)), sol
    if best is None:
        best = sol
    else:
        prob = problem(robot, motor, knots, "l2", True, solver_cache, gap, dock_time_s)  # the least-slack solution's
    res = _result(prob, best, margin, time.perf_counter() - start,
                  least_violation_nm=float(viol) if math.isfinite(viol) else None,
                  attempts=tuple(attempts))
    return res, (best if best is not sol and best.get("success") else None)


def _gap_of(result: CollocationResult) -> SwingGap | None:
    """The :class:`SwingGap` a result was planned for (from its trajectory's metadata)."""
    g = result.trajectory.info.get("gap")
    if not g:
        return None
    return SwingGap(int(g["hand"]), float(g["spacing_rear_m"]), float(g["spacing_front_m"]),
                    float(g["height_rear_m"]), float(g["height_front_m"]),
                    float(g.get("tilt_start_rad", 0.0)), float(g.get("tilt_end_rad", 0.0)))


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
    T_target = _swing_time(T_target)
    step = check_positive("step", step)
    margin = check_margin(margin)
    note = _notes(progress)
    info = start.trajectory.info
    prob = problem(start.trajectory.robot, start.trajectory.motor, start.knots, "l2", True,
                   gap=_gap_of(start), dock_time_s=float(info.get("dock_time_s", DOCK_TIME_S)))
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


def _solve_auto(prob, margin, seed, guesses, T_range, note, start) -> CollocationResult:
    """Least effort with T free (from a cold start at CONTINUATION_START), then continuation in
    T from that optimum both ways (warm-started from the previous point's solution and
    multipliers) until the least envelope slack turns positive, with a safeguarded secant on
    the slack at each edge: the feasible window."""
    lo, hi = check_T_range(T_range)
    slack_prob = problem(prob.robot, prob.motor, prob.knots, "l2", True, prob.cache_mode, prob.gap,
                         prob.dock_time_s)
    scan: dict[float, ScanPoint] = {}
    sols: dict[float, dict[str, Any]] = {}

    # 1. least effort with T free over the whole range, from a cold start at CONTINUATION_START
    T0 = min(max(CONTINUATION_START, lo), hi)
    x_cold = slack_prob.initial_guess(T0)
    free0 = slack_prob.solve_nlp((T0, T0), x_cold, margin=margin, mode="free")
    if free0["success"]:
        x_cold = free0["x"]
    best = prob.solve_nlp((lo, hi), x_cold, margin=margin, mode="effort")
    note(f"least effort with T free: T = {best['T']:.4f} s ({best['status']})")
    if not best["success"]:
        # as the atlas line's anchor does (:func:`.sequence._anchor`): the least envelope slack
        # with T free, and where that is inside the envelope, the least effort with T free from
        # it (hand 1 at X0: the effort solve from the free optimum at 0.65 s ran to 400
        # iterations; this route reaches the same optimum, T = 0.7342 s, in 63 + 25)
        _, retry, _ = _effort_from_least_slack(prob, slack_prob, (lo, hi), x_cold, margin)
        if retry is not None:
            note(f"least effort with T free from the least slack: T = {retry['T']:.4f} s ({retry['status']})")
            if retry["success"]:
                best = retry
    if not best["success"]:
        first = slack_prob.solve_nlp((T0, T0), x_cold, margin=margin, mode="slack")
        scan[T0] = ScanPoint(T0, float(first["s"]) if first["success"] else math.inf, first["status"])
        if first["success"] and first["s"] <= 0.0:
            best = prob.solve_nlp((lo, hi), first["x"], margin=margin, mode="effort")
        if not best["success"]:
            viol, records, least = least_violation(T0, robot=prob.robot, motor=prob.motor, margin=margin,
                                                   knots=prob.knots, guesses=guesses, seed=seed,
                                                   solver_cache=prob.cache_mode, gap=prob.gap,
                                                   dock_time_s=prob.dock_time_s)
            return _result(slack_prob, least or first, margin, time.perf_counter() - start,
                           least_violation_nm=float(viol),
                           scan=tuple(sorted(scan.values(), key=lambda p: p.T)), attempts=tuple(records))
    T_star = float(best["T"])
    T0 = round(T_star / DT) * DT
    if prob is slack_prob:  # same NLP: start from the optimum's primal and dual values
        first = slack_prob.solve_nlp((T0, T0), best["x"], margin=margin, mode="slack", lam=best["lam"],
                                     warm=True)
    else:
        first = slack_prob.solve_nlp((T0, T0), best["x"], margin=margin, mode="slack")
    sols[T0] = first
    scan[T0] = ScanPoint(T0, float(first["s"]) if first["success"] else math.inf, first["status"])

    def at_from(T: float, T_from: float) -> float:
        """Least slack at T, warm-started from the solution at T_from (on the same branch)."""
        src = sols[T_from]
        sol = slack_prob.solve_nlp((T, T), src["x"], margin=margin, mode="slack", lam=src["lam"], warm=True)
        if not sol["success"]:  # a warm start that fails: retry cold, as before
            sol = slack_prob.solve_nlp((T, T), src["x"], margin=margin, mode="slack")
        value = float(sol["s"]) if sol["success"] else math.inf
        sols[T] = sol
        scan[T] = ScanPoint(float(T), value, sol["status"])
        note(f"T={T:.3f} s: least envelope slack {sol['s']:+.4f} N m ({sol['status']})")
        return value

    edges = []
    for direction, limit in ((-1.0, lo), (+1.0, hi)):
        T_in = T0
        T_out = None
        # continuation along the branch of solutions, warm-started step by step; once the
        # slack's slope through the last two points puts its zero within a step, the step
        # ends a quarter of WINDOW_TOL short of it instead (no far overshoot to solve)
        T_prev = None
        while True:
            step = T_STEP
            if T_prev is not None:
                s_in, s_prev = scan[T_in].slack_nm, scan[T_prev].slack_nm
                slope = (s_in - s_prev) / abs(T_in - T_prev)  # per second outwards
                if slope > 0.0 and s_in < 0.0:
                    step = min(T_STEP, max(0.5 * WINDOW_TOL, -s_in / slope - 0.25 * WINDOW_TOL))
            Tn = round(T_in + direction * step, 6)
            if (direction < 0 and Tn < limit - 1e-9) or (direction > 0 and Tn > limit + 1e-9):
                break
            if at_from(Tn, T_in) <= 0.0:
                T_prev, T_in = T_in, Tn
            else:
                T_out = Tn
                break
        if T_out is not None:
            # the edge: a safeguarded secant (regula falsi) on the slack, which is smooth along
            # the branch, aimed a quarter of WINDOW_TOL inside the estimated root and at least
            # half of it from either end, so that a good estimate and one more step close the
            # bracket; bisection after two moves of the same end (regula falsi's slow case)
            a, b = T_in, T_out
            d, half = direction, 0.5 * WINDOW_TOL  # d: from a (inside) towards b (outside)
            last, repeats = None, 0
            while abs(b - a) > WINDOW_TOL:
                sa, sb = scan[a].slack_nm, scan[b].slack_nm
                if repeats >= 2 or not (math.isfinite(sb) and sb > sa):
                    c = 0.5 * (a + b)
                else:
                    c = a + (b - a) * (-sa) / (sb - sa) - d * 0.25 * WINDOW_TOL
                    c = min(max(d * (c - a), half), d * (b - a) - half) * d + a
                c = round(c, 6)
                moved = "a" if at_from(c, a) <= 0.0 else "b"
                if moved == "a":
                    a = c
                else:
                    b = c
                repeats = repeats + 1 if moved == last else 1
                last = moved
                if repeats > 2:
                    repeats = 0
            T_in = a
        edges.append(T_in)
    window = (float(edges[0]), float(edges[1]))
    note(f"feasible window {window[0]:.3f} .. {window[1]:.3f} s")
    T_fixed = min(max(T0, math.ceil(window[0] / DT - 1e-9) * DT), math.floor(window[1] / DT + 1e-9) * DT)
    final = prob.solve_nlp((T_fixed, T_fixed), best["x"], margin=margin, mode="effort")
    note(f"least-effort T = {T_star:.4f} s (saved at {T_fixed:.3f} s)")
    return _result(prob, final, margin, time.perf_counter() - start, window_s=window,
                   least_effort_T_s=float(T_star), scan=tuple(sorted(scan.values(), key=lambda p: p.T)))


def _guess_from(prob: CollocationProblem, trajectory: Trajectory) -> np.ndarray:
    """A decision vector for ``prob`` from a solved swing of the same hand across another gap:
    the swing's (theta, theta', theta'') at the collocation points (its Hermite-Simpson
    resampling interpolated), plus a quintic blend of the change in the boundary postures, so
    that the guess starts and ends exactly in ``prob``'s postures, at rest."""
    T = float(trajectory.T)
    tau = prob.tau
    t_pts = tau * T
    tr = trajectory
    q, qd, qdd = (np.stack([np.interp(t_pts, tr.t, arr[:, i]) for i in range(3)], axis=-1)
                  for arr in (tr.q, tr.qd, tr.qdd))
    b, db, ddb = (10 * tau**3 - 15 * tau**4 + 6 * tau**5, 30 * tau**2 - 60 * tau**3 + 30 * tau**4,
                  60 * tau - 180 * tau**2 + 120 * tau**3)
    d0, d1 = prob.q_start - tr.q[0], prob.q_end - tr.q[-1]
    q = q + (1.0 - b)[:, None] * d0 + b[:, None] * d1
    qd = qd + (db[:, None] * (d1 - d0)) / T
    qdd = qdd + (ddb[:, None] * (d1 - d0)) / T**2
    return prob.pack(q, qd, qdd, T)


def solve_near(
    start: Trajectory,
    *,
    robot: RobotParams = PAPER_ROBOT,
    motor: MotorParams = PAPER_MOTOR,
    hand: int = 2,
    spacing: float | tuple[float, float] | None = None,
    height: float | tuple[float, float] = 0.0,
    tilt: float | tuple[float, float] = 0.0,
    margin: float = 0.0,
    knots: int = DEFAULT_KNOTS,
    T_range: tuple[float, float] = T_SEARCH_RANGE,
    solver_cache: str = "auto",
    dock_time_s: float = DOCK_TIME_S,
) -> CollocationResult | None:
    """The least-effort swing across a gap, found from a solved swing of the same hand across
    a neighbouring gap (``start``, e.g. the regular ladder's least-effort swing): the gap's
    problem (the same built solver: only the bars and the boundary postures differ) solved
    with T free over ``T_range`` from ``start`` (:func:`_guess_from`), then at that T rounded to
    whole DT steps, warm-started. The local optimum next to ``start``'s, in two solves instead
    of ``solve(T="auto")``'s window search (no window is measured). None if either solve fails
    or the swing is not motor-feasible (then ``solve(T="auto")`` is the way)."""
    t0 = time.perf_counter()
    margin = check_margin(margin)
    gap = swing_gap(hand, spacing, height, robot, tilt)
    plan_robot = gap.planning_robot(robot)
    if start.robot != plan_robot:
        raise ParameterError(f"start was planned for another robot than hand {gap.hand}'s view")
    lo, hi = check_T_range(T_range)
    prob = problem(plan_robot, motor, check_knots(knots), "l2", True, solver_cache, gap,
                   check_dock_time(dock_time_s))
    best = prob.solve_nlp((lo, hi), _guess_from(prob, start), margin=margin, mode="effort")
    if not best["success"]:
        return None
    return _finish(prob, best, margin, (lo, hi), t0)


def _finish(prob: CollocationProblem, best: dict[str, Any], margin: float, T_range: tuple[float, float],
            t0: float) -> CollocationResult | None:
    """The least-effort swing with T free (``best``, converged) saved at its T rounded to whole
    DT steps inside ``T_range`` (warm-started), measured; None unless motor-feasible. A swing
    inside the envelope at the collocation points whose DT-resampled swing overshoots it (by
    more than :data:`RESAMPLED_ENVELOPE_TOL`, the interpolants between points of an active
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
    res = _result(prob, final, margin, time.perf_counter() - t0, least_effort_T_s=T_star)
    if res.feasible or res.envelope_margin_min_nm_points < -ENVELOPE_TOL:
        return res if res.feasible else None
    for m in POLISH_MARGINS:  # inside at the points, outside between them: keep a margin
        if m <= margin:
            continue
        sol = prob.solve_nlp((T_fixed, T_fixed), final["x"], margin=m, mode="effort", lam=final["lam"], warm=True)
        if not sol["success"]:
            sol = prob.solve_nlp((T_fixed, T_fixed), final["x"], margin=m, mode="effort")
        if sol["success"]:  # measured (and judged) on the envelope asked for, as any swing
            res = _result(prob, sol, margin, time.perf_counter() - t0, least_effort_T_s=T_star,
                          attempts=({"polish_margin": m, "status": sol["status"]},))
            if res.feasible:
                return res
    return None


def _posture_shift(prob: CollocationProblem, x: np.ndarray, q_start: np.ndarray, q_end: np.ndarray) -> np.ndarray:
    """A decision vector of another gap's problem (postures ``q_start``, ``q_end``) moved to
    ``prob``'s postures by the quintic blend of :func:`_guess_from` (at rest at both ends)."""
    sol = prob.unpack(x)
    T, tau = sol["T"], prob.tau
    b, db, ddb = (10 * tau**3 - 15 * tau**4 + 6 * tau**5, 30 * tau**2 - 60 * tau**3 + 30 * tau**4,
                  60 * tau - 180 * tau**2 + 120 * tau**3)
    d0, d1 = prob.q_start - q_start, prob.q_end - q_end
    q = sol["q"] + (1.0 - b)[:, None] * d0 + b[:, None] * d1
    qd = sol["qd"] + (db[:, None] * (d1 - d0)) / T
    qdd = sol["qdd"] + (ddb[:, None] * (d1 - d0)) / T**2
    return prob.pack(q, qd, qdd, T)


def _trajectory_gap(trajectory: Trajectory) -> SwingGap:
    """The :class:`SwingGap` a trajectory was planned for (its metadata; the default gap if none)."""
    g = trajectory.info.get("gap")
    if not g:
        return swing_gap(2, None, 0.0, trajectory.robot)
    return SwingGap(int(g["hand"]), float(g["spacing_rear_m"]), float(g["spacing_front_m"]),
                    float(g["height_rear_m"]), float(g["height_front_m"]),
                    float(g.get("tilt_start_rad", 0.0)), float(g.get("tilt_end_rad", 0.0)))


def solve_by_continuation(
    start: Trajectory,
    *,
    robot: RobotParams = PAPER_ROBOT,
    motor: MotorParams = PAPER_MOTOR,
    hand: int = 2,
    spacing: float | tuple[float, float] | None = None,
    height: float | tuple[float, float] = 0.0,
    tilt: float | tuple[float, float] = 0.0,
    margin: float = 0.0,
    knots: int = DEFAULT_KNOTS,
    T_range: tuple[float, float] = T_SEARCH_RANGE,
    solver_cache: str = "auto",
    dock_time_s: float = DOCK_TIME_S,
    steps: int = GAP_STEPS,
    max_solves: int = GAP_MAX_SOLVES,
) -> CollocationResult | None:
    """:func:`solve_near` by continuation in the gap's geometry: the bars moved from ``start``'s
    gap (its metadata) to the target in ``steps`` equal steps of the spacings, heights and tilts, the
    least effort with T free solved at each from the previous step's solution (its postures
    moved by a quintic blend), a step whose solve fails halved (at most ``max_solves`` solves
    in all: bounded time). Where a direct jump from the regular swing leaves the branch (IPOPT
    at its iteration limit), the small steps follow it. The last step as :func:`solve_near`
    saves it (T rounded to DT, a margin where the resampled swing overshoots). None where a
    step cannot be made or the swing is not motor-feasible."""
    t0 = time.perf_counter()
    margin = check_margin(margin)
    steps = check_int("steps", steps, low=1)
    max_solves = check_int("max_solves", max_solves, low=1)
    target = swing_gap(hand, spacing, height, robot, tilt)
    plan_robot = target.planning_robot(robot)
    if start.robot != plan_robot:
        raise ParameterError(f"start was planned for another robot than hand {target.hand}'s view")
    origin = _trajectory_gap(start)
    if origin.hand != target.hand:
        raise ParameterError(f"start is a swing of hand {origin.hand}, not of hand {target.hand}")
    lo, hi = check_T_range(T_range)
    knots, dock_time_s = check_knots(knots), check_dock_time(dock_time_s)
    a0, a1 = (np.array([g.spacing_rear_m, g.spacing_front_m, g.height_rear_m, g.height_front_m,
                        g.tilt_start_rad, g.tilt_end_rad]) for g in (origin, target))

    def prob_at(f: float) -> CollocationProblem:
        v = a1 if f >= 1.0 else a0 + f * (a1 - a0)
        gap = target if f >= 1.0 else swing_gap(target.hand, (v[0], v[1]), (v[2], v[3]), robot, (v[4], v[5]))
        return problem(plan_robot, motor, knots, "l2", True, solver_cache, gap, dock_time_s)

    done, step, solves = 0.0, 1.0 / steps, 0
    prob = prob_at(0.0)
    prev = None
    x = _guess_from(prob, start)
    q_start, q_end = prob.q_start, prob.q_end
    while done < 1.0 - 1e-12:
        if solves >= max_solves:
            return None
        f = min(1.0, done + step)
        prob = prob_at(f)
        sol = prob.solve_nlp((lo, hi), _posture_shift(prob, x, q_start, q_end), margin=margin, mode="effort")
        solves += 1
        if not sol["success"]:
            step *= 0.5
            continue
        done, x, prev = f, sol["x"], sol
        q_start, q_end = prob.q_start, prob.q_end
    return _finish(prob, prev, margin, (lo, hi), t0)


__all__ = [
    "CONTINUATION_START",
    "ENVELOPE_TOL",
    "GAP_MAX_SOLVES",
    "GAP_STEPS",
    "POLISH_MARGINS",
    "RESAMPLED_ENVELOPE_TOL",
    "T_SEARCH_RANGE",
    "T_STEP",
    "WINDOW_TOL",
    "CollocationResult",
    "ScanPoint",
    "least_violation",
    "solve",
    "solve_by_continuation",
    "solve_near",
    "violation_by_continuation",
]
