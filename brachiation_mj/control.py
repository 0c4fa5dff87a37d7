"""The paper's "feed-forward with a feedback loop": planned torque plus PD on theta2, theta3.

    U_j = U_j,plan(t) + kp_j (theta_j,plan(t) - theta_j) + kd_j (theta_j,plan'(t) - theta_j'),  j = 2, 3

turned into armature voltages for MuJoCo's dcmotor by the current drive of
:func:`brachiation_mj.motor.drive_voltage` (i = U / (gear Kt), limited to the stall current;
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

``feedback="tvlqr"`` replaces the PD by time-varying LQR on the whole state (as the
brachiation robots AcroMonk and RicMonk track their collocation swings): the passive
theta1 is then corrected too, through the coupling. The plant is linearized along the
trajectory by central differences of one RK4 step of eq. 2-9 at the trajectory's step,
x = (theta, theta'), u = (U2, U3), and the gains come from the backward Riccati recursion

    K_k = (R + B_k^T P_{k+1} B_k)^-1 B_k^T P_{k+1} A_k,
    P_k = Q + A_k^T P_{k+1} (A_k - B_k K_k),   P_N = Q_f,

with Bryson's-rule weights (:data:`LQR_STATE_SCALE`, :data:`LQR_TORQUE_SCALE`):
U = U_plan(t) - K_k (x - x_plan(t)).
"""

from __future__ import annotations

import numpy as np

from brachiation_mj import analytic
from brachiation_mj.errors import ParameterError
from brachiation_mj.motor import drive_voltage
from brachiation_mj.params import PAPER_MOTOR, PAPER_ROBOT, MotorParams, RobotParams
from brachiation_mj.trajectory import Trajectory

#: Closed-loop bandwidth (rad/s) of the default PD gains.
BANDWIDTH: float = 30.0


def default_gains(robot: RobotParams = PAPER_ROBOT, bandwidth: float = BANDWIDTH):
    """(kp, kd) for (theta2, theta3): kp = J w^2, kd = 2 J w (critical damping)."""
    j2 = robot.m2 * robot.a2**2 + robot.I2
    j3 = j2 + robot.m3 * robot.a3**2 + robot.I3
    kp = (j2 * bandwidth**2, j3 * bandwidth**2)
    kd = (2.0 * j2 * bandwidth, 2.0 * j3 * bandwidth)
    return kp, kd


DEFAULT_KP, DEFAULT_KD = default_gains()

#: Feedback laws of :class:`TrackingController`.
FEEDBACK: tuple[str, ...] = ("pd", "tvlqr")
#: Bryson's-rule scales of the TVLQR state cost: the acceptable error of each angle (rad)
#: and angular velocity (rad/s), paper order.
LQR_STATE_SCALE: tuple[float, ...] = (0.005, 0.01, 0.01, 0.05, 0.1, 0.1)
#: Acceptable feedback torque (N m) of each motor in the TVLQR cost.
LQR_TORQUE_SCALE: float = 0.3
#: Terminal state cost, as a multiple of the running cost.
LQR_TERMINAL_FACTOR: float = 10.0


def linearize(trajectory: Trajectory, eps: float = 1e-6):
    """(A_k, B_k) of one RK4 step along the trajectory, shapes (N, 6, 6) and (N, 6, 2).

    Central differences of :func:`analytic.rk4_step` at each sample, the torque held over
    the step (as MuJoCo holds ctrl), evaluated for all samples at once.
    """
    robot = trajectory.robot
    dt = np.diff(trajectory.t)[:, None]
    x = np.concatenate([trajectory.q, trajectory.qd], axis=1)[:-1]
    u = trajectory.u[:-1]
    n = x.shape[0]

    def step(xb, ub, dtb):
        q1, qd1 = analytic.rk4_step(xb[..., :3], xb[..., 3:], ub, dtb, robot)
        return np.concatenate([q1, qd1], axis=-1)

    A = np.empty((n, 6, 6))
    B = np.empty((n, 6, 2))
    for i in range(6):
        d = np.zeros(6)
        d[i] = eps
        A[:, :, i] = (step(x + d, u, dt) - step(x - d, u, dt)) / (2 * eps)
    for i in range(2):
        d = np.zeros(2)
        d[i] = eps
        B[:, :, i] = (step(x, u + d, dt) - step(x, u - d, dt)) / (2 * eps)
    return A, B


def tvlqr_gains(trajectory: Trajectory, state_scale=LQR_STATE_SCALE,
                torque_scale: float = LQR_TORQUE_SCALE,
                terminal_factor: float = LQR_TERMINAL_FACTOR) -> np.ndarray:
    """Feedback gains K_k (N + 1, 2, 6) of time-varying LQR along ``trajectory``.

    The last gain (k = N, at and after T) is the first one of the backward recursion.
    """
    scale = np.asarray(state_scale, dtype=float)
    if scale.shape != (6,) or not np.all(np.isfinite(scale)) or np.any(scale <= 0):
        raise ParameterError(f"state_scale must be 6 numbers > 0, got {scale.tolist()!r}")
    if not (np.isfinite(torque_scale) and torque_scale > 0):
        raise ParameterError(f"torque_scale must be > 0, got {torque_scale!r}")
    Q = np.diag(1.0 / scale**2)
    R = np.eye(2) / torque_scale**2
    A, B = linearize(trajectory)
    n = A.shape[0]
    K = np.empty((n + 1, 2, 6))
    P = terminal_factor * Q
    for k in range(n - 1, -1, -1):
        a, b = A[k], B[k]
        bp = b.T @ P
        K[k] = np.linalg.solve(R + bp @ b, bp @ a)
        P = Q + a.T @ P @ (a - b @ K[k])
        P = 0.5 * (P + P.T)
    K[n] = K[n - 1]
    return K


class TrackingController:
    """Planned torque plus PD on theta2 and theta3, and the dcmotor voltages that deliver it."""

    def __init__(
        self,
        trajectory: Trajectory,
        motor: MotorParams = PAPER_MOTOR,
        kp: tuple[float, float] = DEFAULT_KP,
        kd: tuple[float, float] = DEFAULT_KD,
        feedback: str = "pd",
    ) -> None:
        if feedback not in FEEDBACK:
            raise ParameterError(f"feedback must be one of {FEEDBACK}, got {feedback!r}")
        self.feedback = feedback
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
        self._K = tvlqr_gains(trajectory) if feedback == "tvlqr" else None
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
        if self._K is not None:
            k = int(np.clip(np.searchsorted(self._t, t + 1e-9, side="right") - 1, 0, len(self._t) - 1))
            err = np.concatenate([q - q_p, qd - qd_p])
            return u_p - self._K[k] @ err
        return u_p + self.kp * (q_p[1:] - q[1:]) + self.kd * (qd_p[1:] - qd[1:])

    def voltage(self, t: float, q, qd) -> np.ndarray:
        """Armature voltages (V) for the motors in ctrl order (U2's, U3's)."""
        qd = np.asarray(qd, dtype=float)
        return drive_voltage(self.torque(t, q, qd), qd[1:], self.motor)


__all__ = ["BANDWIDTH", "DEFAULT_KD", "DEFAULT_KP", "FEEDBACK", "TrackingController", "default_gains",
           "linearize", "tvlqr_gains"]
