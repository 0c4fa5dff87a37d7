"""A solved swing (:class:`CollocationResult`, :class:`ScanPoint`), how it is measured and judged.

Every figure of a :class:`CollocationResult` is measured on the DT-resampled trajectory
(:mod:`.resample`) with :mod:`brachiation_mj.planning.metrics` (:func:`measure`), except
``envelope_margin_min_nm_points`` and ``least_violation_nm``, which are at the 2N + 1
collocation points the NLP constrains.

The verdict (:func:`verdict`), one meaning everywhere: a swing is motor-feasible when its
solve converged, the torques of every played sample (the DT grid the simulation plays) are
inside the margined motor envelope at the sample's joint speeds (margin >= 0, no tolerance),
and its capsules keep clear of the bars on the samples (to :data:`CLEARANCE_TOL_M`). A
least-effort solution is first refined (:func:`.played.refine`) so that interpolants
overshooting between collocation points do not fail a swing the samples would pass.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from brachiation_mj.planning import metrics
from brachiation_mj.planning.collocation.clearance import HOOK_WINDOW_FRACTION, clearance
from brachiation_mj.planning.collocation.played import refine
from brachiation_mj.planning.collocation.problem import CollocationProblem
from brachiation_mj.planning.collocation.resample import resample
from brachiation_mj.planning.gaps import describe
from brachiation_mj.planning.trajectory import Trajectory
from brachiation_mj.robot import dynamics
from brachiation_mj.robot.params import DT

#: Envelope violation (N m) at the collocation points below which an NLP solution is inside
#: its rows there (to IPOPT's tolerance). Not part of the verdict, which is on the samples.
ENVELOPE_TOL: float = 1e-6
#: Clearance (m) by which a capsule may be inside a bar's surface on the samples and still be
#: clear: the clearance rows hold at the collocation points, and the interpolants between them
#: dip by tens of micrometres where a capsule grazes a bar (the end posture touches bar_target).
CLEARANCE_TOL_M: float = 1e-4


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
        """The figures ``brachiation-mj find --json`` prints
        (:func:`brachiation_mj.planning.metrics.find_summary` of :meth:`to_dict` and the trajectory)."""
        return metrics.find_summary(self.to_dict(), self.trajectory)


def measure(
    prob: CollocationProblem, sol: dict[str, Any], margin: float, wall: float, **extra: Any
) -> CollocationResult:
    """The :class:`CollocationResult` of the NLP solution ``sol`` of ``prob``: resampled to DT
    (:mod:`.resample`) and measured there, the envelope also at the collocation points; a
    least-effort solution refined first (:func:`.played.refine`); feasible by :func:`verdict`
    on the ``margin``-ed envelope at the played samples. ``wall`` (s) and ``extra`` (fields of
    the result) are stored as given."""
    sol = refine(prob, sol, margin)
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
    u_pts = prob.torques(sol["x"])[1:].T
    env_pts = metrics.envelope_margins(u_pts, sol["qd"][:, 1:], motor, margin)
    feasible = verdict(sol["success"], float(env_margined.min()), float(gap.min()))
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
    for key, name in (
        ("least_violation_nm", "least_violation_nm"),
        ("window_s", "window"),
        ("least_effort_T_s", "least_effort_T"),
    ):
        if extra.get(key) is not None:
            info[name] = extra[key]
    traj = Trajectory(t, q, qd, qdd, u, method="collocation", robot=robot, motor=motor, status=sol["status"], info=info)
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


def verdict(success: bool, played_margin_nm: float, clearance_m: float) -> bool:
    """Motor-feasible (module doc): the solve converged, the least margin inside the margined
    envelope over the played samples is >= 0 N m, and the least clearance there is at least
    -:data:`CLEARANCE_TOL_M`."""
    return bool(success and played_margin_nm >= 0.0 and clearance_m >= -CLEARANCE_TOL_M)


__all__ = ["CLEARANCE_TOL_M", "ENVELOPE_TOL", "CollocationResult", "ScanPoint", "measure", "verdict"]
