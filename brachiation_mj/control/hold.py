"""The hold between two swings: both hands on bars, the motors' windings as the brake.

After a catch both hooks are pinned (the hand-bar connect equalities): link 1, link 2 and the
ladder between the two bars form a rigid triangle, and the only free coordinate left is the
body's absolute angle phi3 = theta1 + theta3 (eq. 2-1's angles: moving theta3 by +d and
theta2 by -d keeps theta1 and phi2 = theta1 + theta2 + theta3, so both hooks, fixed). The
joint torques (U2, U3) act on it only through U3 - U2 (the generalized force along
n = (0, -1, 1)); U2 + U3 only loads the two arms against the bars (the constraint carries it,
the motors burn I^2 R for nothing). Tracking the rest of the swing plan after the catch
costs: the catch comes up to 80 ms before T, and after T the tracker keeps the plan's last
torque (U3 - U2 = -0.29 N m for hand 2, which accelerated the robot hanging from one hand, not
an equilibrium of the closed chain) with its feedback against it, so both motors sat at about
0.2 A, stalled (seed 0, 8 bars: 0.26 J per 0.1 s dwell, 1.3 J in all).

The hold instead applies, least-norm (U2 + U3 = 0: the least copper loss), the torque that
holds the body at the plan's final posture q_h against gravity (eq. 2-9 at rest, W(q_h, 0);
:func:`hold_torque`)

    U3 - U2 = W3(q_h, 0) - W2(q_h, 0) - kp (phi3 - phi3_h) - kd phi3',

and drives it as a bare current R i (i = U / (gear eta Kt)), without the back-EMF term of
:func:`~brachiation_mj.robot.motor.drive_voltage`: the armatures' own back-EMF brakes the body
(Kt^2 gear^2 eta / R = 0.106 N m s per motor on the joint, :func:`winding_damping`) at no
supply energy. The planner's rest postures hang the body vertically
(:func:`~brachiation_mj.robot.postures.hanging_posture`): there the gravity torque is zero.
kp, kd (:func:`hold_gains`) make the body, with gravity's stiffness m3 g a3 and the windings'
braking, critically damped at :data:`HOLD_BANDWIDTH` (20 1/s):
the catch comes up to 80 ms before T with the body still turning at up to 1.9 rad/s, and the
next swing's plan starts at rest. With kp = kd = 0 (the windings shorted, 0 V) the dwell draws
nothing but the body creeps (its slow pole at -2.5 1/s) and the next swing started up to 90 mrad
off its plan: the realistic ladder fell to 88 of 100 (seeds 0-99).
"""

from __future__ import annotations

import numpy as np

from brachiation_mj.checks import check_number, check_positive
from brachiation_mj.errors import ParameterError
from brachiation_mj.robot.dynamics import as_state, bias_forces
from brachiation_mj.robot.params import PAPER_MOTOR, PAPER_ROBOT, MotorParams, RobotParams
from brachiation_mj.robot.postures import BODY_TURN


def hold_torque(q_hold, robot: RobotParams = PAPER_ROBOT) -> np.ndarray:
    """(U2, U3) in N m, paper order: the least-norm torque holding the closed chain (both hooks
    pinned) at rest at ``q_hold`` (rad), U3 - U2 = W3 - W2 of eq. 2-9 at zero speed, U2 + U3 = 0."""
    q = as_state("q_hold", q_hold)
    if q.shape != (3,):
        raise ParameterError(f"q_hold must be one posture (theta1, theta2, theta3) in rad, got shape {q.shape}")
    w = bias_forces(q, np.zeros(3), robot)
    f = float(w[2] - w[1])  # the body's gravity torque about the shoulder, arms fixed
    return np.array([-0.5 * f, 0.5 * f])


#: The held body's settling rate (rad/s, critically damped): both poles of the body's angle
#: about the shoulder at -20 1/s (0.41 of a start error left after the 0.1 s dwell), a quarter
#: of 1 / (velocity filter + delay) = 77 1/s of the realistic sensing (8 ms + 5 ms): at 40 1/s
#: (30 deg of phase lost to them) the realistic ladder reached bar 21 in 97 of 100 (seeds 0-99),
#: some dwells leaving the body swinging at 0.9 rad/s.
HOLD_BANDWIDTH: float = 20.0


def body_inertia(robot: RobotParams = PAPER_ROBOT) -> float:
    """The body's moment of inertia about the shoulder (kg m^2): I3 + m3 a3^2."""
    return robot.I3 + robot.m3 * robot.a3**2


def winding_damping(motor: MotorParams = PAPER_MOTOR) -> float:
    """A shorted motor's braking on its joint (N m s): Kt^2 gear^2 eta / R."""
    return motor.torque_constant**2 * motor.gear_ratio**2 * motor.gear_efficiency / motor.resistance


def hold_gains(
    robot: RobotParams = PAPER_ROBOT, motor: MotorParams = PAPER_MOTOR, bandwidth: float = HOLD_BANDWIDTH
) -> tuple[float, float]:
    """(kp, kd) in N m/rad, N m s/rad on the body's angle phi3: with gravity's stiffness
    m3 g a3 and the two shorted windings' 2 Kt^2 gear^2 eta / R (both act on phi3 with the arms
    held) the body's poles are both at -``bandwidth``: J w^2 = m3 g a3 + kp, 2 J w = 2 c + kd
    (each at least 0)."""
    bandwidth = check_positive("bandwidth", bandwidth)
    j = body_inertia(robot)
    kp = max(j * bandwidth**2 - robot.m3 * robot.g * robot.a3, 0.0)
    kd = max(2.0 * j * bandwidth - 2.0 * winding_damping(motor), 0.0)
    return kp, kd


class BodyHold:
    """The hold at ``q_hold`` (paper order, rad; the plan's rest posture) for ``robot`` and
    ``motor``: :func:`hold_torque` plus the PD of :func:`hold_gains` on the body's angle,
    least-norm; in Python floats (it runs at every step of a dwell)."""

    def __init__(
        self,
        q_hold,
        robot: RobotParams = PAPER_ROBOT,
        motor: MotorParams = PAPER_MOTOR,
        bandwidth: float = HOLD_BANDWIDTH,
    ) -> None:
        self.q_hold = as_state("q_hold", q_hold).copy()
        self.gravity_torque = hold_torque(self.q_hold, robot)
        self.kp, self.kd = hold_gains(robot, motor, bandwidth)
        self.motor = motor
        self._phi = float(self.q_hold[0] + self.q_hold[2])
        self._u0 = tuple(self.gravity_torque.tolist())
        self._drive = (
            motor.gear_ratio * motor.gear_efficiency * motor.torque_constant,
            motor.stall_current,
            motor.resistance,
            motor.rated_voltage,
        )

    def torque(self, q, qd) -> tuple[float, float]:
        """(U2, U3) in N m at the state (q, qd) (paper order):
        U3 - U2 = W3 - W2 at q_hold - kp (phi3 - phi3_hold) - kd phi3', U2 + U3 = W2 + W3's part (0)."""
        f = -self.kp * ((q[0] + q[2]) - self._phi) - self.kd * (qd[0] + qd[2])
        return self._u0[0] - 0.5 * f, self._u0[1] + 0.5 * f

    def voltage(self, u) -> tuple[float, float]:
        """:func:`braking_voltage` of the torques ``u`` (N m) in floats."""
        g, i_max, r, v_max = self._drive
        v2, v3 = (min(max(r * min(max(x / g, -i_max), i_max), -v_max), v_max) for x in u)
        return v2, v3


#: Time (s) a dwell takes to turn the body into a tilted swing's start posture
#: (:class:`BodyTurn`), added to the dwell: a quintic of 0.4 rad in 0.3 s peaks at 26 rad/s^2.
TURN_TIME: float = 0.3


class BodyTurn:
    """The dwell's turn of the body into the start posture ``q_to`` (paper order, rad, a tilted
    swing's: :mod:`brachiation_mj.planning.gaps`) with both hooks pinned: the body's angle
    phi3's reference moves from ``phi_from`` (rad, where the body is when the turn starts) to
    q_to's along a quintic in ``duration`` (s; at rest at both ends), then stays. The torque is
    :class:`BodyHold`'s about the moving reference, with the reference's gravity torque
    (:func:`hold_torque` at the posture turned along (0, -1, 1)), its inertia torque
    (:func:`body_inertia`) and the windings' braking (:func:`winding_damping`, both motors) fed
    forward, least-norm:

        U3 - U2 = W3 - W2 at q_ref + J phi3_ref'' + 2 c phi3_ref' - kp (phi3 - phi3_ref) - kd (phi3' - phi3_ref').

    phi3 and its rate are the same in either hand's view, and so is this torque in the model's
    joints (U2 = -U3): it can run on either tracker's view of the state."""

    def __init__(
        self,
        phi_from: float,
        q_to,
        robot: RobotParams = PAPER_ROBOT,
        motor: MotorParams = PAPER_MOTOR,
        duration: float = TURN_TIME,
        bandwidth: float = HOLD_BANDWIDTH,
    ) -> None:
        phi_from = check_number("phi_from", phi_from)
        self.q_to = as_state("q_to", q_to).copy()
        self.robot, self.duration = robot, check_positive("duration", duration)
        self.phi_from, self.phi_to = phi_from, float(self.q_to[0] + self.q_to[2])
        self.kp, self.kd = hold_gains(robot, motor, bandwidth)
        self._j, self._c2 = body_inertia(robot), 2.0 * winding_damping(motor)

    def reference(self, t: float) -> tuple[float, float, float]:
        """phi3's reference (rad), rate (rad/s) and acceleration (rad/s^2) at ``t`` (s) into the turn."""
        s = min(max(t / self.duration, 0.0), 1.0)
        d, T = self.phi_to - self.phi_from, self.duration
        b = s**3 * (10.0 - 15.0 * s + 6.0 * s * s)
        db = 30.0 * s * s * (1.0 - s) ** 2
        ddb = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s)
        return self.phi_from + d * b, d * db / T, d * ddb / T**2

    def torque(self, t: float, q, qd) -> tuple[float, float]:
        """(U2, U3) in N m at ``t`` (s) into the turn, at the state (q, qd) of either view."""
        phi, w, a = self.reference(t)
        q_ref = self.q_to + (phi - self.phi_to) * np.array(BODY_TURN)
        g = hold_torque(q_ref, self.robot)
        f = (
            float(g[1] - g[0])
            + self._j * a
            + self._c2 * w
            - self.kp * ((q[0] + q[2]) - phi)
            - self.kd * ((qd[0] + qd[2]) - w)
        )
        return -0.5 * f, 0.5 * f


def braking_voltage(torque, motor: MotorParams = PAPER_MOTOR) -> np.ndarray:
    """Armature voltages (V) R i for the joint torques ``torque`` (N m) without back-EMF
    compensation: at rest the torque, in motion the back-EMF's current brakes the joint.
    The current is clipped to the stall current, the voltage to the rated one."""
    u = np.asarray(torque, dtype=float)
    cur = np.clip(
        u / (motor.gear_ratio * motor.gear_efficiency * motor.torque_constant),
        -motor.stall_current,
        motor.stall_current,
    )
    return np.clip(motor.resistance * cur, -motor.rated_voltage, motor.rated_voltage)


__all__ = [
    "HOLD_BANDWIDTH",
    "TURN_TIME",
    "BodyHold",
    "BodyTurn",
    "body_inertia",
    "braking_voltage",
    "hold_gains",
    "hold_torque",
    "winding_damping",
]
