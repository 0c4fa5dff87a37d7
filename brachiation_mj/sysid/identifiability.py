"""Identifiability: which parameters (and combinations) the logs determine, by the rank of the
identification Jacobian.

The Jacobian J of the residual (:class:`~brachiation_mj.sysid.identification.Problem`) with
respect to the parameters, each in units of its prior, is taken by central differences (one
batch of rollouts on the ``mujoco.sysid`` threads). With its columns normalized, a parameter is
determined when adding its column to those already chosen keeps the smallest singular value
above ``rank_tol``: the columns are taken greedily in :data:`PRIORITY` order, so that what a
user can weigh or read off a datasheet (masses first, then resistances) is what is left to the
prior. The right singular vectors of the singular values below ``rank_tol`` are the
combinations the logs cannot tell apart (``null_space``).

What the theory says, and what this finds: the swing of a planar chain depends on its
inertial parameters only through base combinations, here six,
J1 = m1 a1^2 + I1 + (m0 + m2 + m3) l1^2, J2 = m2 a2^2 + I2, J3 = m3 a3^2 + I3,
S1 = m1 a1 + (m0 + m2 + m3) l1, s2 = m2 a2, s3 = m3 a3 (the terms of paper eq. 2-9), so with the
lengths known the four masses are not determined. Without currents the motors' torques are known
only through Kt / R and the back-EMF Kt^2 / R, and the hook carries no torque (U1 = 0), so all of
eq. 2-9 may be multiplied by one factor: one more combination (every inertial parameter, every
friction and both resistances together) is undetermined, and the masses do not fix it. Logged
currents fix it (i = (v - Kt gear omega) / R gives R and Kt apart).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from brachiation_mj.sysid.identification import Problem

#: The order in which parameters are taken as determined (the later, the sooner left to the prior).
PRIORITY: tuple[str, ...] = (
    "a1",
    "a2",
    "a3",
    "I1",
    "I2",
    "I3",
    "mu1",
    "mu2",
    "mu3",
    "Kt2",
    "Kt3",
    "delay",
    "R2",
    "R3",
    "m1",
    "m2",
    "m3",
    "m0",
    "l1",
    "l2",
    "l3",
    "g",
)
#: Relative finite-difference step (in units of each parameter's prior).
STEP: float = 1e-5


def jacobian(problem: Problem, x: np.ndarray, step: float = STEP) -> np.ndarray:
    """d residual / d x at scaled ``x`` (m, n): central differences, one-sided at a bound."""
    x = np.asarray(x, dtype=float)
    lo, hi = problem.params.get_bounds()
    n = x.size
    cols, plan = [x], []
    for i in range(n):
        up, down = x.copy(), x.copy()
        up[i] += step
        down[i] -= step
        if down[i] < lo[i]:
            plan.append((len(cols), 0, step))
            cols.append(up)
        elif up[i] > hi[i]:
            plan.append((0, len(cols), step))
            cols.append(down)
        else:
            plan.append((len(cols), len(cols) + 1, 2 * step))
            cols.extend([up, down])
    R = problem.residual_vector(np.stack(cols, axis=1))
    return np.stack([(R[:, a] - R[:, b]) / h for a, b, h in plan], axis=1)


def base_parameters(robot) -> dict[str, float]:
    """The six base combinations of the inertial parameters of ``robot`` (a RobotParams) that
    the swing from the hook depends on (module docstring): J1, S1, J2, s2, J3, s3 (kg m^2, kg m)."""
    outer = robot.m0 + robot.m2 + robot.m3
    return {
        "J1": robot.m1 * robot.a1**2 + robot.I1 + outer * robot.l1**2,
        "S1": robot.m1 * robot.a1 + outer * robot.l1,
        "J2": robot.m2 * robot.a2**2 + robot.I2,
        "s2": robot.m2 * robot.a2,
        "J3": robot.m3 * robot.a3**2 + robot.I3,
        "s3": robot.m3 * robot.a3,
    }


@dataclasses.dataclass(frozen=True)
class Analysis:
    """Determined and undetermined parameters, the normalized Jacobian's singular values and the
    undetermined combinations (each a dict name -> coefficient, in units of the priors)."""

    names: tuple[str, ...]
    determined: tuple[str, ...]
    undetermined: tuple[str, ...]
    singular_values: tuple[float, ...]
    null_space: tuple[dict[str, float], ...]
    rank_tol: float

    @property
    def rank(self) -> int:
        """The number of parameters the logs determine."""
        return len(self.determined)

    def to_dict(self) -> dict:
        """The analysis as JSON-ready values, with the method's description."""
        return {
            "determined": list(self.determined),
            "undetermined": list(self.undetermined),
            "rank": self.rank,
            "singular_values": list(self.singular_values),
            "null_space": [dict(v) for v in self.null_space],
            "rank_tol": self.rank_tol,
            "method": "greedy rank of the column-normalized identification Jacobian (central differences "
            "at the prior), priority: " + ", ".join(p for p in PRIORITY if p in self.names),
        }


def analyse_jacobian(J: np.ndarray, names, rank_tol: float) -> Analysis:
    """:class:`Analysis` of a Jacobian whose columns are ``names``."""
    names = list(names)
    norms = np.linalg.norm(J, axis=0)
    top = float(norms.max()) if norms.size else 0.0
    Jn = J / np.where(norms > 0, norms, 1.0)
    chosen: list[int] = []
    order = sorted(range(len(names)), key=lambda i: PRIORITY.index(names[i]) if names[i] in PRIORITY else 99)
    for i in order:
        if norms[i] <= rank_tol * top:
            continue
        trial = chosen + [i]
        if np.linalg.svd(Jn[:, trial], compute_uv=False)[-1] > rank_tol:
            chosen.append(i)
    _, s, vt = np.linalg.svd(Jn, full_matrices=False)
    null = []
    for k in np.flatnonzero(s <= rank_tol * max(1.0, float(s[0]))):
        v = vt[k] / np.where(norms > 0, norms, 1.0)
        v = v / np.max(np.abs(v))
        null.append({names[j]: float(v[j]) for j in range(len(names)) if abs(v[j]) > 1e-3})
    determined = tuple(n for n in names if names.index(n) in chosen)
    return Analysis(
        tuple(names),
        determined,
        tuple(n for n in names if n not in determined),
        tuple(float(v) for v in s),
        tuple(null),
        rank_tol,
    )


def analyse(problem: Problem) -> Analysis:
    """Which of ``problem``'s parameters its logs determine, at the prior."""
    J = jacobian(problem, problem.params.as_vector())
    return analyse_jacobian(J, problem.names, problem.config.rank_tol)


__all__ = ["Analysis", "PRIORITY", "STEP", "analyse", "analyse_jacobian", "base_parameters", "jacobian"]
