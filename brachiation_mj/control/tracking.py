"""The paper's "feed-forward with a feedback loop": planned torque plus PD on theta2, theta3.

    U_j = U_j,plan(t) + kp_j (theta_j,plan(t) - theta_j) + kd_j (theta_j,plan'(t) - theta_j'),  j = 2, 3

turned into armature voltages for MuJoCo's dcmotor by the current drive of
:func:`brachiation_mj.robot.motor.drive_voltage` (i = U / (gear Kt), limited to the stall current;
v = R i + Ke omega_motor, clipped to 24 V) at every physics step. Link 1 (the hook) is passive
and gets no feedback: its error is corrected only through the dynamics.

Default gains: a critically damped second-order loop of bandwidth :data:`BANDWIDTH` on each
joint, with the joint's own inertia about the shoulder, kp = J w^2, kd = 2 J w, where
J2 = m2 a2^2 + I2 (link 2) and J3 = J2 + m3 a3^2 + I3 (body and link 2 together), Table 2:
J2 = 0.00394 kg m^2, J3 = 0.0140 kg m^2 -> kp = (3.5, 12.6) N m/rad, kd = (0.24, 0.84) N m s/rad
at 30 rad/s. An error of 0.01 rad then asks 0.04-0.13 N m, a few percent of the 1.784 N m stall
torque, so the feedback fits in a margin of a few percent of the envelope.
Planned values between samples are interpolated linearly from the trajectory; after T the
controller holds the final posture (planned torque held at its last value, zero velocity).
"""

from __future__ import annotations

import numpy as np

from brachiation_mj.errors import ParameterError
from brachiation_mj.planning.trajectory import Trajectory
from brachiation_mj.robot.dynamics import shoulder_inertias
from brachiation_mj.robot.motor import drive_voltage
from brachiation_mj.robot.params import PAPER_MOTOR, PAPER_ROBOT, MotorParams, RobotParams

#: Closed-loop bandwidth (rad/s) of the default PD gains.
BANDWIDTH: float = 30.0


def default_gains(robot: RobotParams = PAPER_ROBOT, bandwidth: float = BANDWIDTH):
    """(kp, kd) for (theta2, theta3): kp = J w^2, kd = 2 J w (critical damping), with
    (J2, J3) from :func:`brachiation_mj.robot.dynamics.shoulder_inertias`."""
    j2, j3 = shoulder_inertias(robot)
    kp = (j2 * bandwidth**2, j3 * bandwidth**2)
    kd = (2.0 * j2 * bandwidth, 2.0 * j3 * bandwidth)
    return kp, kd


DEFAULT_KP, DEFAULT_KD = default_gains()


class TrackingController:
    """Planned torque plus PD on theta2 and theta3, and the dcmotor voltages that deliver it."""

    def __init__(
        self,
        trajectory: Trajectory,
        motor: MotorParams = PAPER_MOTOR,
        kp: tuple[float, float] = DEFAULT_KP,
        kd: tuple[float, float] = DEFAULT_KD,
    ) -> None:
        self.trajectory = trajectory
        self.motor = motor
        self.kp = np.asarray(kp, dtype=float)
        self.kd = np.asarray(kd, dtype=float)
        for name, g in (("kp", self.kp), ("kd", self.kd)):
            if g.shape != (2,) or not np.all(np.isfinite(g)) or np.any(g < 0):
                raise ParameterError(f"{name} must be two finite gains >= 0, got {g.tolist()!r}")
        self._t = trajectory.t
        self._q = trajectory.q
        self._qd = trajectory.qd
        self._u = trajectory.u
        self.reset()

    def reset(self) -> None:
        """Forget any state (this controller keeps none; kept for the interface)."""

    def planned(self, t: float):
        """(q, qd, u) planned at time ``t`` (s); after T the final posture, at rest."""
        tr = self._t
        if t >= tr[-1]:
            return self._q[-1].copy(), np.zeros(3), self._u[-1].copy()
        if t <= 0.0:
            return self._q[0].copy(), self._qd[0].copy(), self._u[0].copy()
        i = int(np.searchsorted(tr, t, side="right") - 1)
        w = (t - tr[i]) / (tr[i + 1] - tr[i])
        lerp = lambda a: (1.0 - w) * a[i] + w * a[i + 1]  # noqa: E731
        return lerp(self._q), lerp(self._qd), lerp(self._u)

    def torque(self, t: float, q, qd) -> np.ndarray:
        """(U2, U3) in N m: planned torque plus PD on theta2, theta3 (paper-order q, qd)."""
        q_p, qd_p, u_p = self.planned(t)
        q = np.asarray(q, dtype=float)
        qd = np.asarray(qd, dtype=float)
        return u_p + self.kp * (q_p[1:] - q[1:]) + self.kd * (qd_p[1:] - qd[1:])

    def voltage(self, t: float, q, qd) -> np.ndarray:
        """Armature voltages (V) for the motors in ctrl order (U2's, U3's)."""
        qd = np.asarray(qd, dtype=float)
        return drive_voltage(self.torque(t, q, qd), qd[1:], self.motor)


__all__ = ["BANDWIDTH", "DEFAULT_KD", "DEFAULT_KP", "TrackingController", "default_gains"]
