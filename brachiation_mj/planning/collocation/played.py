"""The motor envelope at the played samples: where it is judged, and how a swing is made to hold it.

The simulation plays a swing's torques at its control steps, every DT (the samples of
:func:`.resample.sample_times`); a swing is motor-feasible when the torque of every sample is
inside the envelope of Table 3 at the sample's joint speeds (:func:`played_margins` >= 0).
The problem imposes the envelope at its 2N + 1 collocation points; between them the
Hermite-Simpson interpolants can overshoot an active bound. :func:`refine` removes that
overshoot: where a sample is outside, the envelope rows of the collocation points of its
interval are moved inside by the sample's shortfall (the backoff of
:meth:`~.problem.CollocationProblem.solve_nlp`), and the least effort is solved again, warm,
until every sample is inside (at most :data:`REFINE_ROUNDS` solves). A swing whose samples
hold the envelope is thus not failed for its interpolants, and none whose samples leave it
is passed.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from brachiation_mj.planning import metrics
from brachiation_mj.planning.collocation.problem import CollocationProblem
from brachiation_mj.planning.collocation.resample import resample
from brachiation_mj.robot.params import DT

#: Most re-solves of :func:`refine`.
REFINE_ROUNDS: int = 6
#: Factor on a sample's shortfall by which :func:`refine` moves its interval's rows inside
#: (more than the shortfall: the interpolant's overshoot moves with the points' torques).
REFINE_GAIN: float = 1.5


def played_margins(prob: CollocationProblem, sol: dict[str, Any], margin: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(t, margins): the sample times (s) of the NLP solution ``sol`` and each sample's distance
    (N m) inside the ``margin``-ed envelope, per motor ((n, 2): U2's and U3's; negative:
    outside)."""
    t, _, qd, _, u = resample(sol["q"], sol["qd"], sol["qdd"], sol["T"], DT, prob.robot)
    return t, metrics.envelope_margins(u, qd[:, 1:], prob.motor, margin)


def needed_backoff(prob: CollocationProblem, sol: dict[str, Any], margin: float = 0.0) -> np.ndarray | None:
    """The backoff (2 x M, N m) with which ``sol`` would be solved again so that its samples
    come inside: ``sol``'s own, raised at the three points of each interval holding a sample
    outside by :data:`REFINE_GAIN` times that sample's shortfall. None if every sample is
    inside already."""
    t, env = played_margins(prob, sol, margin)
    short = np.minimum(env, 0.0)
    if not (short < 0.0).any():
        return None
    backoff = prob.backoff(sol.get("backoff"))
    h = sol["T"] / prob.N
    k = np.minimum((t / h).astype(int), prob.N - 1)
    for motor in range(2):
        for j in np.flatnonzero(short[:, motor] < 0.0):
            cols = slice(2 * k[j], 2 * k[j] + 3)
            backoff[motor, cols] = np.maximum(
                backoff[motor, cols], backoff[motor, cols] - REFINE_GAIN * short[j, motor]
            )
    return backoff


def refine(prob: CollocationProblem, sol: dict[str, Any], margin: float = 0.0) -> dict[str, Any]:
    """The least-effort solution ``sol`` (converged, ``mode="effort"``, a fixed T) solved again
    until its played samples are inside the envelope (module doc); ``sol`` itself if they are,
    or if it is not such a solution. A re-solve that fails ends the refinement with the last
    converged solution (its samples then say it is outside). ``iterations`` counts all."""
    if not sol.get("success") or sol.get("mode") != "effort":
        return sol
    its = sol["iterations"]
    for _ in range(REFINE_ROUNDS):
        backoff = needed_backoff(prob, sol, margin)
        if backoff is None:
            break
        T = sol["T"]
        nxt = prob.solve_nlp((T, T), sol["x"], margin=margin, mode="effort", lam=sol["lam"], warm=True, backoff=backoff)
        if not nxt["success"]:
            nxt = prob.solve_nlp((T, T), sol["x"], margin=margin, mode="effort", backoff=backoff)
        its += nxt["iterations"]
        if not nxt["success"]:
            break
        sol = nxt
    return {**sol, "iterations": its}


__all__ = ["REFINE_GAIN", "REFINE_ROUNDS", "needed_backoff", "played_margins", "refine"]
