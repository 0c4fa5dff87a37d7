"""The least-effort swing time and its feasible window (``solve(T="auto")``).

Least effort with T free, then a warm-started continuation of the least envelope slack in T
both ways from it and a safeguarded secant on each edge of the feasible window (to
:data:`WINDOW_TOL`); the optimum's T is rounded to whole DT steps inside the window and
solved once more at that T. A T of the secant counts as inside only if its least slack is
<= 0 and the least effort from it passes the verdict of every swing (:func:`.result.verdict`,
the envelope at the played samples), so the window's edges are where a fixed-T solve's
answer changes. Past each edge the window search tries what a fixed-T solve tries before it
answers infeasible, at the points of the :data:`PROBE_STEP` grid: the least effort followed
from the nearest least-effort swing known, and the least slack from the starting guesses
(:func:`~.violation.least_violation_of`); where either gives a swing that passes the verdict
(another branch of solutions), the window goes on from it to its own edge, and the next grid
point past that is tried in turn.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from brachiation_mj.checks import check_T_range
from brachiation_mj.planning.collocation.played import refine
from brachiation_mj.planning.collocation.problem import CollocationProblem
from brachiation_mj.planning.collocation.result import CollocationResult, ScanPoint, measure
from brachiation_mj.planning.collocation.violation import (
    CONTINUATION_START,
    T_STEP,
    effort_from_least_slack,
    l2_problem,
    least_violation_of,
    stretched,
)
from brachiation_mj.robot.params import DT

#: Tolerance (s) on the edges of the feasible window.
WINDOW_TOL: float = 0.0005
#: Spacing (s) of the grid of T at which the window search tries the starting guesses past
#: each edge (module doc).
PROBE_STEP: float = 0.005


@dataclass(frozen=True)
class WindowSolutions:
    """The NLP solutions a window search (:func:`solve_window`) computed on its way, for the
    fixed-T solves of the same problem (:mod:`.branch`): ``anchor`` the least-effort swing with
    T free (None if none converged), ``slack`` the least-slack solutions (of the L2 problem) by
    the T they were solved at, ``effort`` the motor-feasible least-effort solutions (refined,
    :func:`~.played.refine`) by T, ``window`` (s) the feasible window (None if none) and
    ``saved_T`` (s) the whole-DT T the optimum was solved again at (None without a window)."""

    anchor: dict[str, Any] | None
    slack: dict[float, dict[str, Any]]
    effort: dict[float, dict[str, Any]]
    window: tuple[float, float] | None
    saved_T: float | None = None


def solve_window(
    prob: CollocationProblem, margin: float, seed: int, guesses: int, T_range: tuple[float, float], note, start: float
) -> tuple[CollocationResult, WindowSolutions]:
    """The ``T="auto"`` path of :func:`~.search.solve` on ``prob``: least effort with T free
    over ``T_range`` (from a cold start at CONTINUATION_START), then continuation in T from that
    optimum both ways (warm-started from the previous point's solution and multipliers) until
    the least envelope slack turns positive, with a safeguarded secant on the slack at each
    edge: the feasible window. Where no least-effort swing converges, the multi-start least
    violation at the start's T (``guesses``, ``seed``). ``note(message)`` after each stage,
    ``start`` the :func:`time.perf_counter` the wall time counts from. Returns (the result, the
    :class:`WindowSolutions` behind it)."""
    lo, hi = check_T_range(T_range)
    slack_prob = l2_problem(prob)
    scan: dict[float, ScanPoint] = {}
    sols: dict[float, dict[str, Any]] = {}
    efforts: dict[float, dict[str, Any]] = {}

    # 1. least effort with T free over the whole range, from a cold start at CONTINUATION_START
    T0 = min(max(CONTINUATION_START, lo), hi)
    x_cold = slack_prob.initial_guess(T0)
    free0 = slack_prob.solve_nlp((T0, T0), x_cold, margin=margin, mode="free")
    if free0["success"]:
        x_cold = free0["x"]
    x_prob = x_cold
    if prob is not slack_prob:  # the L1 problem's variables: the same swing, its |u| bounds
        guess = slack_prob.unpack(x_cold)
        x_prob = prob.pack(guess["q"], guess["qd"], guess["qdd"], guess["T"])
    best = prob.solve_nlp((lo, hi), x_prob, margin=margin, mode="effort")
    note(f"least effort with T free: T = {best['T']:.4f} s ({best['status']})")
    if not best["success"]:
        # as the atlas line's anchor does (:func:`.sequence.line_anchor`): the least envelope
        # slack with T free, and where that is inside the envelope, the least effort with T free
        # from it (a route to the same optimum where the effort solve from the free one stalls)
        _, retry, _ = effort_from_least_slack(prob, slack_prob, (lo, hi), x_cold, margin)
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
            viol, records, least = least_violation_of(prob, T0, margin, guesses, seed)
            res = measure(
                slack_prob,
                least or first,
                margin,
                time.perf_counter() - start,
                least_violation_nm=float(viol),
                scan=tuple(sorted(scan.values(), key=lambda p: p.T)),
                attempts=tuple(records),
            )
            return res, WindowSolutions(None, dict(sols), {}, None)
    T_star = float(best["T"])
    T0 = round(T_star / DT) * DT
    if prob is slack_prob:  # same NLP: start from the optimum's primal and dual values
        first = slack_prob.solve_nlp((T0, T0), best["x"], margin=margin, mode="slack", lam=best["lam"], warm=True)
    else:
        x_l2 = slack_prob.pack(best["q"], best["qd"], best["qdd"], T0)
        first = slack_prob.solve_nlp((T0, T0), x_l2, margin=margin, mode="slack")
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

    def effort_near(T: float) -> dict[str, Any] | None:
        """The least effort at T followed from the nearest motor-feasible least-effort swing
        known (the optimum or a verified point), warm, in steps of at most T_STEP; refined."""
        src = min([best, *efforts.values()], key=lambda e: abs(e["T"] - T))
        n = max(1, int(math.ceil(abs(T - src["T"]) / T_STEP - 1e-9)))
        sol = src
        for Tc in np.linspace(src["T"], T, n + 1)[1:]:
            Tc = float(T if abs(Tc - T) < 1e-12 else Tc)
            x0 = stretched(prob, sol["x"], Tc)
            nxt = prob.solve_nlp(
                (Tc, Tc), x0, margin=margin, mode="effort", lam=sol["lam"], warm=True, backoff=sol.get("backoff")
            )
            if not nxt["success"]:
                return None
            sol = nxt
        return refine(prob, sol, margin)

    def verified(T: float) -> bool:
        """Whether a least-effort swing at T passes the verdict of every swing
        (:func:`~.result.verdict`, at the played samples): from the least-slack solution at T,
        else followed from the nearest least-effort swing known (:func:`effort_near`)."""
        src = sols[T]
        x0 = prob.pack(src["q"], src["qd"], src["qdd"], T)
        first = refine(prob, prob.solve_nlp((T, T), x0, margin=margin, mode="effort"), margin)
        for sol in (first, None):
            if sol is None:
                sol = effort_near(T)
            if (
                sol is not None
                and sol["success"]
                and abs(sol["T"] - T) < 1e-9
                and measure(prob, sol, margin, 0.0).feasible
            ):
                efforts[T] = sol
                return True
        return False

    def edge_from(direction: float, T_start: float, limit: float) -> float:
        """From T_start (inside, its least slack in ``sols``) outwards: the continuation, the
        secant on the slack and the verdict at the edge. Returns the edge (the last T that
        passes the verdict; nan if none does)."""
        T_in = T_start
        T_out = None
        # continuation along the branch of solutions, warm-started step by step; once the
        # slack's slope through the last two points puts its zero within a step, the step
        # ends a quarter of WINDOW_TOL short of it instead (no far overshoot to solve)
        T_prev = None
        path = [T_start]  # the points of the continuation inside the envelope, outwards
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
                path.append(Tn)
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
                moved = "a" if at_from(c, a) <= 0.0 and verified(c) else "b"
                if moved == "a":
                    a = c
                else:
                    b = c
                repeats = repeats + 1 if moved == last else 1
                last = moved
                if repeats > 2:
                    repeats = 0
            T_in = a
        # the edge by the verdict: where its least effort fails at the played samples (the
        # slack is at the collocation points), the nearest point of the path inwards that
        # passes, then a bisection on the verdict between the two
        if T_in not in efforts and not verified(T_in):
            b = T_in
            inner = [t for t in reversed(path) if direction * (t - b) < 0.0]
            passed = next((t for t in inner if t in efforts or verified(t)), None)
            if passed is None:
                return math.nan
            a = passed
            while abs(b - a) > WINDOW_TOL:
                c = round(0.5 * (a + b), 6)
                if at_from(c, a) <= 0.0 and verified(c):
                    a = c
                else:
                    b = c
            T_in = a
        return T_in

    def probe(T: float) -> bool:
        """Whether a swing at T passes the verdict (then its least slack, <= 0, kept in
        ``sols`` and ``scan``, the swing in ``efforts``): the least effort followed from the
        nearest one known (:func:`effort_near`), else the least slack from the starting
        guesses and the least effort from it (:func:`verified`)."""
        near = effort_near(T)
        if (
            near is not None
            and near["success"]
            and abs(near["T"] - T) < 1e-9
            and measure(prob, near, margin, 0.0).feasible
        ):
            x0 = slack_prob.pack(near["q"], near["qd"], near["qdd"], T)
            inside = slack_prob.solve_nlp((T, T), x0, margin=margin, mode="slack")
            if inside["success"] and inside["s"] <= 0.0:
                note(f"T={T:.4f} s: a least-effort swing followed from the nearest known one passes the verdict")
                sols[T] = inside
                scan[T] = ScanPoint(float(T), float(inside["s"]), inside["status"])
                efforts[T] = near
                return True
        viol, _, least = least_violation_of(prob, T, margin, guesses, seed, continuation=False)
        note(f"T={T:.4f} s: least envelope slack {viol:+.4f} N m from the starting guesses")
        if least is None or viol > 0.0:
            return False
        sols[T] = least
        scan[T] = ScanPoint(float(T), float(viol), least["status"])
        return verified(T)

    edges = []
    for direction, limit in ((-1.0, lo), (+1.0, hi)):
        edge = edge_from(direction, T0, limit)
        while not math.isnan(edge):
            # the next point of the PROBE_STEP grid past the edge
            k = math.floor(edge / PROBE_STEP + 1e-9) + 1 if direction > 0 else math.ceil(edge / PROBE_STEP - 1e-9) - 1
            T_probe = round(k * PROBE_STEP, 6)
            if (direction < 0 and T_probe < lo - 1e-9) or (direction > 0 and T_probe > hi + 1e-9):
                break
            if not probe(T_probe):
                break
            edge = edge_from(direction, T_probe, limit)
        edges.append(edge)
    window: tuple[float, float] | None = None
    T_fixed = T0
    if not any(math.isnan(e) for e in edges):  # nan: no point of that side passes the verdict
        window = (float(edges[0]), float(edges[1]))
        note(f"feasible window {window[0]:.3f} .. {window[1]:.3f} s")
        T_fixed = min(max(T0, math.ceil(window[0] / DT - 1e-9) * DT), math.floor(window[1] / DT + 1e-9) * DT)
    final = prob.solve_nlp((T_fixed, T_fixed), best["x"], margin=margin, mode="effort")
    note(f"least-effort T = {T_star:.4f} s (saved at {T_fixed:.3f} s)")
    final = refine(prob, final, margin)
    res = measure(
        prob,
        final,
        margin,
        time.perf_counter() - start,
        window_s=window,
        least_effort_T_s=float(T_star),
        scan=tuple(sorted(scan.values(), key=lambda p: p.T)),
    )
    if res.feasible:
        efforts[T_fixed] = final
    return res, WindowSolutions(best, dict(sols), efforts, window, T_fixed if window is not None else None)


__all__ = ["PROBE_STEP", "WINDOW_TOL", "WindowSolutions", "solve_window"]
