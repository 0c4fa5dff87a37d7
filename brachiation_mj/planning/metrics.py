"""Figures of merit of a planned swing, one statement each, shared by both planners, the
demo and ``brachiation-mj find``.

- E1, E2 of the paper (eqs. 3-4, 3-5): ``E1 = Q1 U4 + Q2 |theta3'(T)|``, ``E2 = |Q3 (theta1f - theta1e)|``,
  U4 = sum over the samples of ``|U2| + |U3|`` (N m); weights :class:`Weights`.
- effort: the integral of U2^2 + U3^2 over the swing (N^2 m^2 s; trapezoidal rule on the
  samples); :func:`effort_l1` the integral of ``|U2| + |U3|`` (N m s).
- envelope margin: the least distance (N m) of (U2, U3) inside the Table 3 envelope at their
  joint speeds (theta2', theta3'), over the samples and both motors
  (:func:`brachiation_mj.robot.motor.envelope_margin`); negative outside.

Default weights make each term of E1, E2 dimensionless and of order one:
Q1 = 1 / ((N+1) tau_s), so Q1 U4 is the mean of ``|U2| + |U3|`` in units of the stall torque;
Q2 = 1 / omega_0; Q3 = X / r_bar, so E2 = 1 when an error of theta1 alone (turning the whole
robot about hook 1, which moves hook 2 by X per radian) puts hook 2 one bar radius off.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from brachiation_mj.checks import check_nonnegative
from brachiation_mj.planning.trajectory import Trajectory
from brachiation_mj.robot import motor as motor_mod
from brachiation_mj.robot.params import (
    BAR_RADIUS,
    DT,
    FINAL_POSTURE,
    PAPER_MOTOR,
    PAPER_ROBOT,
    SWING_TIME,
    MotorParams,
    RobotParams,
    bar_spacing,
    swing_steps,
)


@dataclass(frozen=True)
class Weights:
    """Q1 (1/(N m)), Q2 (s/rad), Q3 (1/rad) of eqs. 3-4/3-5."""

    Q1: float
    Q2: float
    Q3: float

    def __post_init__(self) -> None:
        for name in ("Q1", "Q2", "Q3"):
            check_nonnegative(f"weight {name}", getattr(self, name))

    def to_dict(self) -> dict[str, float]:
        """The weights as ``{"Q1": ..., "Q2": ..., "Q3": ...}``."""
        return {"Q1": self.Q1, "Q2": self.Q2, "Q3": self.Q3}


def weights_for_samples(n_samples: int, robot: RobotParams = PAPER_ROBOT, motor: MotorParams = PAPER_MOTOR) -> Weights:
    """Default weights for a swing of ``n_samples`` samples: Q1 = 1/(n_samples tau_s),
    Q2 = 1/omega_0, Q3 = X / r_bar."""
    return Weights(
        Q1=1.0 / (n_samples * motor.stall_torque),
        Q2=1.0 / motor.no_load_speed,
        Q3=bar_spacing(robot) / BAR_RADIUS,
    )


def default_weights(
    T: float = SWING_TIME, robot: RobotParams = PAPER_ROBOT, motor: MotorParams = PAPER_MOTOR, dt: float = DT
) -> Weights:
    """:func:`weights_for_samples` for the N + 1 samples of T at ``dt`` (T checked)."""
    return weights_for_samples(swing_steps(T, dt) + 1, robot, motor)


def scores(u2, u3, theta1_end, theta3d_end, weights: Weights, theta1_final: float = FINAL_POSTURE[0]):
    """(E1, E2) of eqs. 3-4/3-5 from torques (N+1, ...) and end values (...) (numpy, batched)."""
    u4 = np.sum(np.abs(u2) + np.abs(u3), axis=0)
    e1 = weights.Q1 * u4 + weights.Q2 * np.abs(theta3d_end)
    e2 = np.abs(weights.Q3 * (theta1_final - theta1_end))
    return e1, e2


def score(
    trajectory: Trajectory, weights: Weights | None = None, theta1_final: float = FINAL_POSTURE[0]
) -> tuple[float, float]:
    """(E1, E2) of eqs. 3-4/3-5 for any Trajectory (U4 summed over its samples).

    Default weights are :func:`weights_for_samples` for the trajectory's own sample count,
    so trajectories sampled differently stay comparable.
    """
    tr = trajectory
    if weights is None:
        weights = weights_for_samples(tr.t.size, tr.robot, tr.motor)
    e1, e2 = scores(tr.u[:, 0], tr.u[:, 1], tr.q[-1, 0], tr.qd[-1, 2], weights, theta1_final)
    return float(e1), float(e2)


def effort(t, u) -> float:
    """The integral of U2^2 + U3^2 (N^2 m^2 s) over samples ``t`` (s), ``u`` (n, 2) (trapezoid)."""
    return float(np.trapezoid(np.sum(np.asarray(u) ** 2, axis=1), t))


def effort_l1(t, u) -> float:
    """The integral of ``|U2| + |U3|`` (N m s), the paper's L1 effort (trapezoid)."""
    return float(np.trapezoid(np.sum(np.abs(np.asarray(u)), axis=1), t))


def envelope_margins(u, omega, motor: MotorParams = PAPER_MOTOR, margin: float = 0.0) -> np.ndarray:
    """Distance (N m) of each torque inside the envelope (shrunk by ``margin``), per sample and
    motor: ``u`` (n, 2) = (U2, U3) at ``omega`` (n, 2) = (theta2', theta3')."""
    return motor_mod.envelope_margin(u, omega, motor, margin)


def envelope_margin_min(u, omega, motor: MotorParams = PAPER_MOTOR, margin: float = 0.0) -> float:
    """The least of :func:`envelope_margins` (N m): negative = outside the envelope."""
    return float(np.min(envelope_margins(u, omega, motor, margin)))


def trajectory_envelope_margin_min(trajectory: Trajectory, margin: float = 0.0) -> float:
    """:func:`envelope_margin_min` on a trajectory's samples (its own motor)."""
    tr = trajectory
    return envelope_margin_min(tr.u, tr.qd[:, 1:], tr.motor, margin)


def find_summary(figures: dict[str, Any], trajectory: Trajectory) -> dict[str, Any]:
    """The figures ``brachiation-mj find --json`` prints of a collocation swing, from its
    result's :meth:`~brachiation_mj.planning.collocation.CollocationResult.to_dict` (``figures``,
    e.g. a plan cache entry's) and its trajectory (E1, E2 by :func:`score` on it)."""
    e1, e2 = score(trajectory)
    return {
        "method": "collocation",
        "T": figures["T"],
        "feasible": figures["feasible"],
        "theta1_end_error_rad": figures["theta1_end_error_rad"],
        "end_velocity_max_abs": figures["end_velocity_max_abs"],
        "envelope_margin_min_nm": figures["envelope_margin_min_nm"],
        "effort": figures["effort"],
        "E1": e1,
        "E2": e2,
        "wall_time_s": figures["wall_time_s"],
        "status": figures["status"],
        "least_violation_nm": figures["least_violation_nm"],
        "window": figures["window"],
        "least_effort_T": figures["least_effort_T"],
        "clearance_min_m": figures["clearance_min_m"],
        "hand": trajectory.info.get("hand", 2),
        "gap": trajectory.info.get("gap"),
        "dock_time_s": trajectory.info.get("dock_time_s"),
    }


__all__ = [
    "Weights",
    "default_weights",
    "effort",
    "effort_l1",
    "envelope_margin_min",
    "envelope_margins",
    "find_summary",
    "score",
    "scores",
    "trajectory_envelope_margin_min",
    "weights_for_samples",
]
