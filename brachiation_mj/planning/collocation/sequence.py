"""Runs of neighbouring swing times solved by warm-started continuation.

:func:`solve_sequence` solves the fixed-T problem of :func:`~.search.solve` at each T of a run,
in the order given, each from its neighbour's solution (stretched to the new T,
:func:`~.violation.stretched`) and multipliers (IPOPT's warm start, :data:`~.problem.LINE_WARM_OPTIONS`):

- the first point is solved as ``solve(T=...)`` solves it alone (cold, from the quintic guess,
  the least violation from several guesses), unless a ``start`` solution is given;
- after a neighbour with a least-effort solution: the least effort with the envelope, warm;
  converged, that is the point (feasible or not: the figures say). If it does not converge,
  the least effort as ``solve(T=...)`` starts alone (the quintic guess, the envelope free
  first, then least effort, cold, :data:`~.problem.LINE_COLD_OPTIONS`); converged, that is
  the point. (Without this step a line could leave its feasible band on a far least-slack
  branch, infeasible where the point solved alone is feasible.) Where the warm solve converges but
  its swing fails the single-swing test (the envelope on the DT grid) next to a neighbour that
  passed it, the quintic start is tried as well, and kept if its swing passes;
- otherwise the least envelope slack, warm from the neighbour's least-slack solution, or from
  its least-effort one with the slack that swing needs and its multipliers
  (:meth:`~.problem.CollocationProblem.slack_free_multipliers`). A warm slack solve that stops at its iteration limit
  (:data:`~.problem.LINE_WARM_OPTIONS`) is restarted once from where it stopped, with its
  multipliers: such a solve is usually crawling near the optimum with a barrier parameter that
  no longer suits the point (IPOPT's warm start re-centres the neighbour's optimum at mu_init
  and then creeps back), and a restart resets it. Still unsolved, it is retried cold. A slack
  <= 0 means inside at the collocation points, and the least effort is then solved from that
  point (as ``solve`` polishes it);
- a point whose solves all fail is solved cold as ``solve`` would, or, with
  ``cold_fallback=False``, reported ``warm_failed``.

Every figure is measured as :func:`~.search.solve` measures it (:func:`~.result.measure` on
the DT-resampled swing), so a point solved alone and in a sequence agree where both land on
the same local optimum (tests/planning/test_gaps.py: effort within 1e-6 relative). The
atlas's line, whose verdicts are the fixed-T solve's, is :mod:`.line`; :func:`least_effort_swing`
is the least-effort swing with T free from a cold start (the spacing study's and the plan
cache's).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from brachiation_mj.checks import Progress, check_int, check_seed, check_T_range, report
from brachiation_mj.errors import ParameterError
from brachiation_mj.planning.collocation.fixed_time import solve_fixed
from brachiation_mj.planning.collocation.problem import (
    CollocationProblem,
)
from brachiation_mj.planning.collocation.result import CollocationResult, measure
from brachiation_mj.planning.collocation.swing_problem import swing_problem
from brachiation_mj.planning.collocation.violation import (
    CONTINUATION_START,
    effort_from_least_slack,
    quintic_effort,
    stretched,
)
from brachiation_mj.planning.swing_options import (
    SwingOptions,
    check_swing_time,
    l2_only,
    swing_options,
)
from brachiation_mj.robot.motor import check_margin


@dataclass(frozen=True)
class SequencePoint:
    """One T of :func:`solve_sequence` (units in the names; ``least_violation_nm`` only where
    infeasible). ``warm``: solved from its neighbour (False: the cold ``solve`` path)."""

    T: float  # s
    feasible: bool
    effort_n2m2s: float | None  # integral of U2^2 + U3^2 of the feasible swing (N^2 m^2 s)
    envelope_margin_min_nm: float  # least distance inside the full envelope, DT grid (N m)
    least_violation_nm: float | None
    status: str
    iterations: int  # IPOPT iterations, all solves of this point
    solve_time_s: float  # wall time of this point
    warm: bool
    result: CollocationResult | None = field(default=None, repr=False, compare=False)

    def to_dict(self) -> dict[str, Any]:
        return {
            "T": self.T,
            "feasible": self.feasible,
            "effort_n2m2s": self.effort_n2m2s,
            "envelope_margin_min_nm": self.envelope_margin_min_nm,
            "least_violation_nm": self.least_violation_nm,
            "status": self.status,
            "iterations": self.iterations,
            "solve_time_s": self.solve_time_s,
            "warm": self.warm,
        }


def sequence_point(res: CollocationResult, iterations: int, wall: float, warm: bool) -> SequencePoint:
    """The :class:`SequencePoint` of the solved ``res`` (``iterations``, ``wall`` seconds, warm
    or not), its full result kept."""
    return SequencePoint(
        T=res.T,
        feasible=res.feasible,
        effort_n2m2s=res.effort_n2m2s if res.feasible else None,
        envelope_margin_min_nm=res.envelope_margin_min_nm,
        least_violation_nm=None if res.feasible else res.least_violation_nm,
        status=res.status,
        iterations=iterations,
        solve_time_s=wall,
        warm=warm,
        result=res,
    )


def solve_sequence(
    Ts,
    options: SwingOptions | None = None,
    *,
    keep_results: bool = False,
    progress: Progress | None = None,
    start: dict[str, Any] | None = None,
    cold_fallback: bool = True,
    **overrides: Any,
) -> list[SequencePoint]:
    """Each T (s) of ``Ts`` solved by warm-started continuation from its neighbour (module doc).

    ``options`` and ``overrides`` as :func:`~.search.solve`'s
    (:class:`~brachiation_mj.planning.swing_options.SwingOptions`;
    the L2 problem; ``T_range`` is not used); ``Ts`` (s, any T > 0; a T off the DT grid is sampled as
    ``solve`` samples it), neighbours adjacent (e.g. 0.50, 0.505, ...).
    ``keep_results``: keep each point's full :class:`~.search.CollocationResult` (trajectory
    included) in ``SequencePoint.result``. ``progress(done, total, what)`` after each point.
    ``start``: an NLP solution of the same problem (``x``, ``lam``, ``feasible``: e.g. the
    :func:`line_anchor`'s) that the first point is warm-started from as from a
    neighbour (without it, the first point is solved cold, as ``solve`` solves it alone).
    ``cold_fallback=False``: a point whose warm solves fail is not solved cold again (the
    multi-start least violation can take tens of seconds) but reported infeasible with the
    failed solve's status and no figures; the next point starts from the last solved one.
    """
    try:
        Ts = [check_swing_time(T) for T in Ts]
    except TypeError as exc:
        raise ParameterError(f"Ts must be a sequence of swing times (s), got {Ts!r}") from exc
    if not Ts:
        raise ParameterError("Ts must hold at least one swing time, got none")
    opts = l2_only(swing_options(options, overrides), "solve_sequence")
    margin = check_margin(opts.margin)
    seed = check_seed("seed", opts.seed)
    guesses = check_int("guesses", opts.guesses, low=1)
    prob = problem_of(opts)
    out: list[SequencePoint] = []
    effort_prev: dict[str, Any] | None = None  # the neighbour's least-effort solution (feasible)
    slack_prev: dict[str, Any] | None = None  # the neighbour's least-slack solution
    if start is not None:
        if start.get("feasible"):
            effort_prev = start
        else:
            slack_prev = start
    prev_feasible = bool(start is not None and start.get("feasible"))  # the neighbour's single-swing test
    for i, T in enumerate(Ts):
        t0 = time.perf_counter()
        point = None
        its = 0
        last_status = "no neighbour"
        if i > 0 or start is not None:
            if effort_prev is not None:
                # least effort with the envelope, warm from the neighbour (time-scaled to T);
                # where the envelope is not active this is the free optimum solve() returns
                sol = prob.solve_nlp(
                    (T, T),
                    stretched(prob, effort_prev["x"], T),
                    margin=margin,
                    mode="effort",
                    lam=effort_prev["lam"],
                    warm="line",
                )
                its += sol["iterations"]
                last_status = sol["status"]
                cold_sol = None
                if not sol["success"]:  # as solve(T) starts alone: the quintic guess, envelope free first
                    cold, n_cold = quintic_effort(prob, T, margin, line=True)
                    its += n_cold
                    if cold["success"]:
                        sol = cold_sol = cold
                if sol["success"]:  # the branch's least-effort swing (feasible or not between points)
                    point, effort_prev, slack_prev = measure(prob, sol, margin, 0.0), sol, None
                    if not point.feasible and prev_feasible and sol is not cold_sol:
                        # the band's edge, warm: the swing of the quintic start may still be feasible
                        cold, n_cold = quintic_effort(prob, T, margin, line=True)
                        its += n_cold
                        if cold["success"]:
                            alone = measure(prob, cold, margin, 0.0)
                            if alone.feasible:
                                point, effort_prev = alone, cold
            begin = slack_prev if slack_prev is not None else effort_prev
            if point is None and begin is not None:
                x0 = stretched(prob, begin["x"], T)
                lam0 = begin["lam"]
                if slack_prev is None:  # from a least-effort swing (s = 0): start with the slack it needs
                    x0 = with_needed_slack(prob, x0, margin)
                    lam0 = prob.slack_free_multipliers(lam0)
                slack = prob.solve_nlp((T, T), x0, margin=margin, mode="slack", lam=lam0, warm="line")
                its += slack["iterations"]
                if not slack["success"] and slack["status"] == "Maximum_Iterations_Exceeded":
                    # crawling (module doc): restart from where it stopped, with its multipliers
                    slack = prob.solve_nlp(
                        (T, T), slack["x"], margin=margin, mode="slack", lam=slack["lam"], warm="line"
                    )
                    its += slack["iterations"]
                # a failed warm solve is retried cold from the same point, then from the start
                for retry in [x0] + ([start["x"]] if start is not None else []):
                    if slack["success"]:
                        break
                    slack = prob.solve_nlp(
                        (T, T),
                        with_needed_slack(prob, stretched(prob, retry, T), margin),
                        margin=margin,
                        mode="slack",
                    )
                    its += slack["iterations"]
                last_status = slack["status"]
                if slack["success"] and slack["s"] > 0.0:
                    point = measure(prob, slack, margin, 0.0, least_violation_nm=float(slack["s"]))
                    effort_prev, slack_prev = None, slack
                elif slack["success"]:  # inside at the points: polish least effort from it, as solve() does
                    x0 = prob.pack(slack["q"], slack["qd"], slack["qdd"], T)
                    sol = prob.solve_nlp((T, T), x0, margin=margin, mode="effort")
                    its += sol["iterations"]
                    last_status = sol["status"]
                    if sol["success"]:
                        point, effort_prev, slack_prev = measure(prob, sol, margin, 0.0), sol, None
                    else:
                        effort_prev, slack_prev = None, slack
        warm = point is not None
        if point is None and not cold_fallback and (i > 0 or start is not None):
            out.append(
                SequencePoint(
                    T=T,
                    feasible=False,
                    effort_n2m2s=None,
                    envelope_margin_min_nm=float("nan"),
                    least_violation_nm=None,
                    status=f"warm_failed: {last_status}",
                    iterations=its,
                    solve_time_s=time.perf_counter() - t0,
                    warm=True,
                )
            )
            report(progress, i + 1, len(Ts), f"T={T:.3f} s: warm solves failed")
            prev_feasible = False
            continue
        if point is None:  # the first point, or warm solves that failed: solve()'s own path
            point, fixed = solve_fixed(prob, T, margin, guesses, seed, lambda _m: None, t0)
            its += point.iterations
            effort_prev = fixed if point.feasible else None
            slack_prev = fixed if (not point.feasible and point.least_violation_nm is not None) else None
        wall = time.perf_counter() - t0
        prev_feasible = point.feasible
        p = sequence_point(point, its, wall, warm)
        if not keep_results:
            p = dataclasses.replace(p, result=None)
        out.append(p)
        report(progress, i + 1, len(Ts), f"T={T:.3f} s: {'feasible' if p.feasible else 'infeasible'}")
    return out


def with_needed_slack(prob: CollocationProblem, x, margin: float = 0.0) -> np.ndarray:
    """The decision vector ``x`` with its envelope slack s set to the least that ``x`` needs at
    the collocation points (:meth:`~.problem.CollocationProblem.envelope_slack_needed`, clipped
    to the slack's bounds): a least-slack solve from a least-effort swing (s = 0) then starts
    inside its envelope rows instead of over them."""
    x = np.array(x, dtype=float)
    x[prob.slack_index] = float(np.clip(prob.envelope_slack_needed(x, margin), *prob.slack_bounds()))
    return x


def problem_of(opts: SwingOptions) -> CollocationProblem:
    """The L2 problem of ``opts``'s gap (checked), as the sequence and line functions solve it."""
    return swing_problem(opts, objective="l2").prob


def line_anchor(prob: CollocationProblem, lo: float, hi: float, margin: float) -> tuple[dict[str, Any], int]:
    """The least-effort swing with T free in [lo, hi] (s), as ``solve(T="auto")`` starts: the
    free-envelope optimum at :data:`~.search.CONTINUATION_START` (clipped into the range) from
    the quintic guess, then least effort with the envelope and T free. If that does not
    converge, the least envelope slack with T free instead, and where that is inside the
    envelope (slack <= 0) the least effort with T free from it. Returns (the NLP solution with
    ``feasible`` set, IPOPT iterations)."""
    T0 = min(max(CONTINUATION_START, lo), hi)
    x = prob.initial_guess(T0)
    free = prob.solve_nlp((T0, T0), x, margin=margin, mode="free")
    its = free["iterations"]
    if free["success"]:
        x = free["x"]
    best = prob.solve_nlp((lo, hi), x, margin=margin, mode="effort")
    its += best["iterations"]
    if best["success"]:
        return {**best, "feasible": True}, its
    slack, polished, n = effort_from_least_slack(prob, prob, (lo, hi), x, margin)
    its += n
    if polished is not None and polished["success"]:
        return {**polished, "feasible": True}, its
    return {**slack, "feasible": False}, its


def least_effort_swing(
    T_range: tuple[float, float] | None = None, options: SwingOptions | None = None, **overrides: Any
) -> CollocationResult:
    """The least-effort swing with T free over ``T_range`` (s) from a cold start
    (:func:`line_anchor`), measured as ``solve`` measures a swing (its T is the optimum's, not rounded to DT). Its
    ``feasible`` says whether a motor-feasible swing exists for some T of the range (the
    branch of the cold start's local optimum; where none converges inside the envelope, the
    least-slack swing with ``least_violation_nm``). ``T_range`` None: the options' ``T_range``;
    ``options`` and ``overrides`` as :func:`solve_sequence`'s."""
    opts = l2_only(swing_options(options, overrides), "least_effort_swing")
    lo, hi = check_T_range(opts.T_range if T_range is None else T_range)
    margin = check_margin(opts.margin)
    prob = problem_of(opts)
    t0 = time.perf_counter()
    anchor, its = line_anchor(prob, lo, hi, margin)
    extra = {} if anchor["feasible"] else {"least_violation_nm": float(anchor["s"])}
    return measure(prob, anchor, margin, time.perf_counter() - t0, least_effort_T_s=float(anchor["T"]), **extra)


__all__ = [
    "SequencePoint",
    "least_effort_swing",
    "line_anchor",
    "problem_of",
    "sequence_point",
    "solve_sequence",
    "with_needed_slack",
]
