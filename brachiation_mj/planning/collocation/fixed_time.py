"""Swings at a fixed T: the least effort, and where no motor-feasible swing is found, the
least envelope violation reachable.

At a fixed T (:func:`solve_fixed`) the answer is the branch's stored one where it holds one
at that T (:attr:`.branch.Branch.answers`, measured again); else the swing is solved on the
problem's branch (:func:`answer_on`): inside the branch's window, from its known solutions nearest T. Where that
gives no motor-feasible swing, from the quintic guess (the envelope free first,
:func:`~.violation.quintic_effort`) and from several starting guesses; the least-effort one
that passes the verdict (:func:`~.result.verdict`) is the swing. Where none does, the least
envelope violation reachable is measured from the branch's least-slack solutions nearest T,
from several starting guesses and by continuation in T (:func:`~.violation.least_violation_of`),
and the swing is the least-violation one, marked infeasible.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

from brachiation_mj.planning.collocation.branch import (
    ANSWER_TIMES,
    Branch,
    branch,
    branch_solve,
    effort_from_slack,
    feasible,
    slack_step,
)
from brachiation_mj.planning.collocation.played import refine
from brachiation_mj.planning.collocation.problem import CollocationProblem
from brachiation_mj.planning.collocation.result import CollocationResult, measure
from brachiation_mj.planning.collocation.violation import (
    l2_problem,
    least_violation_of,
    quintic_effort,
    starting_guesses,
)
from brachiation_mj.planning.swing_options import T_SEARCH_RANGE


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
    """The fixed-T path of :func:`~.search.solve` on ``prob`` at ``T`` (s): the answer of the
    problem's branch over ``T_range`` (:func:`~.branch.branch`) stored at ``T``
    (:meth:`~.branch.Branch.answer`), measured again; else :func:`answer_on` that branch.
    ``note(message)`` after each stage, ``start`` the :func:`time.perf_counter` the wall time
    counts from. Returns (result, the NLP solution behind it (x and multipliers; the
    least-slack one when infeasible) or None)."""
    known = branch(prob, margin, seed, guesses, T_range, note)
    stored = known.answer(T)
    if stored is None:
        return answer_on(prob, known, T, margin, guesses, seed, note, start)
    record = {"guess": "the branch's answer at this T", "mode": stored["mode"], "status": stored["status"]}
    if stored["mode"] == "effort":
        res = measure(prob, stored, margin, time.perf_counter() - start, attempts=(record,))
    else:
        slack_prob = l2_problem(prob)
        wall = time.perf_counter() - start
        res = measure(slack_prob, stored, margin, wall, least_violation_nm=float(stored["s"]), attempts=(record,))
    return res, stored


def answer_grid(
    prob: CollocationProblem,
    known: Branch,
    margin: float,
    guesses: int,
    seed: int,
    times: tuple[float, ...] = ANSWER_TIMES,
) -> dict[float, dict[str, Any]]:
    """The fixed-T answers of ``prob`` on its branch ``known`` at each of ``times`` (s), by
    :func:`answer_on` (``known``'s own answers not used): the solution behind each, ``mode``
    ``"effort"`` where the answer is feasible, else ``"slack"`` (its ``s`` the least
    violation); none where no least-slack solve converged."""
    bare = dataclasses.replace(known, answers={})
    out: dict[float, dict[str, Any]] = {}
    for T in times:
        res, sol = answer_on(prob, bare, T, margin, guesses, seed, lambda _m: None, time.perf_counter())
        if sol is not None:
            out[float(T)] = {**sol, "mode": "effort" if res.feasible else "slack"}
    return out


def answer_on(
    prob: CollocationProblem,
    known: Branch,
    T: float,
    margin: float,
    guesses: int,
    seed: int,
    note,
    start: float,
) -> tuple[CollocationResult, dict[str, Any] | None]:
    """The fixed-T answer on ``prob`` at ``T`` (s) solved on its branch ``known``: the
    least-effort motor-feasible swing from the first of these that gives one (each refined,
    :func:`~.played.refine`, and judged by :func:`~.result.verdict`):

    1. inside the window of ``known``, from its known solutions nearest ``T``
       (:func:`~.branch.branch_solve`);
    2. inside the window (or where the problem has none): the quintic guess, the envelope
       free first (:func:`~.violation.quintic_effort`), then ``guesses`` starting guesses
       (``seed``; :func:`~.violation.starting_guesses`), each the envelope free first, then
       least effort. Outside the window the least violation below starts from the same
       guesses, and a least slack inside the envelope there leads to the least effort.

    Where none is feasible, the least violation: from the branch's least-slack solution
    nearest ``T`` (continued to ``T``) and the multi-start least violation
    (:func:`~.violation.least_violation_of`, with its own continuation in T only where the
    branch has no least-slack solutions), and the least effort from the best of them if
    that is inside the envelope (and, outside the window, from the branch's nearest known
    solutions); else the least-violation swing, marked infeasible.
    ``note`` and ``start`` and the return value: as :func:`solve_fixed`'s."""
    attempts: list[dict[str, Any]] = []

    def done(name: str, sol: dict[str, Any] | None) -> tuple[CollocationResult, dict[str, Any]] | None:
        if sol is None:
            return None
        ok = feasible(prob, sol, T, margin)
        attempts.append({"guess": name, "mode": "effort", "status": sol["status"], "feasible": ok})
        if not ok:
            return None
        res = measure(prob, sol, margin, time.perf_counter() - start, attempts=tuple(attempts))
        return res, sol

    if known.inside(T):
        out = done("from the branch's nearest known solutions", branch_solve(prob, known, T, margin))
        if out is not None:
            return out
        note(f"T={T:.3f} s: inside the window, not reached from the branch; other starts")
    if known.inside(T) or known.window is None:
        out = done("quintic, free envelope first", refine(prob, quintic_effort(prob, T, margin)[0], margin))
        if out is not None:
            return out
        found = []
        for name, x in starting_guesses(prob, T, guesses, seed)[1:]:  # the quintic is tried above
            free = prob.solve_nlp((T, T), x, margin=margin, mode="free")
            x0 = free["x"] if free["success"] else x
            sol = refine(prob, prob.solve_nlp((T, T), x0, margin=margin, mode="effort"), margin)
            out = done(f"{name}, free envelope first", sol)
            if out is not None:
                found.append(out)
        if found:
            res, sol = min(found, key=lambda f: f[0].effort_n2m2s)
            return dataclasses.replace(res, wall_time_s=time.perf_counter() - start, attempts=tuple(attempts)), sol
    note(f"T={T:.3f} s: no motor-feasible least-effort swing; measuring the least violation")
    slack_prob = l2_problem(prob)
    # the branch's continuation in T stands in for the one from CONTINUATION_START
    viol, records, best = least_violation_of(prob, T, margin, guesses, seed, continuation=not known.slack)
    attempts += [dict(r, mode="slack") for r in records]
    for s in known.nearest_slack(T, n=1, inside=False):
        sol = slack_step(slack_prob, s, T, margin)
        attempts.append(
            {
                "guess": f"least slack from the branch at T={s['T']:.4f} s",
                "mode": "slack",
                "slack_nm": sol["s"],
                "status": sol["status"],
            }
        )
        if sol["success"] and sol["s"] < viol:
            viol, best = float(sol["s"]), sol
    if best is not None and viol <= 0.0:
        # inside at the points: the least effort from the least-slack point
        out = done("least-slack solution", effort_from_slack(prob, best, margin))
        if out is not None:
            return out
        if not known.inside(T):  # inside the envelope at the points: the branch's swings followed to T
            out = done("from the branch's nearest known solutions", branch_solve(prob, known, T, margin))
            if out is not None:
                return out
    if best is None:
        sol = slack_prob.solve_nlp((T, T), prob.initial_guess(T), margin=margin, mode="slack")
        return measure(slack_prob, sol, margin, time.perf_counter() - start, attempts=tuple(attempts)), None
    res = measure(
        slack_prob,
        best,
        margin,
        time.perf_counter() - start,
        least_violation_nm=float(viol),
        attempts=tuple(attempts),
    )
    return res, best


__all__ = ["answer_grid", "answer_on", "solve_fixed"]
