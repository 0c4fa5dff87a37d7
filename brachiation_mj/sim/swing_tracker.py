"""The tracker of a planned swing: voltages that track a swing plan for either hand.

:class:`SwingTracker` tracks a :class:`~brachiation_mj.sim.swing_plans.SwingPlan`;
:func:`tracker_for` makes one per plan and process.

The controller (``"pd"``: the paper's feed-forward + PD of :mod:`brachiation_mj.control.tracking`,
gains from the view's robot; ``"tvlqr"``: :mod:`brachiation_mj.control.tvlqr`) works in the
plan's view. For a hand-1 swing the measured state is mapped with
:func:`~brachiation_mj.robot.params.mirror_state` (theta1' = phi2 - pi, theta2' = pi - theta3,
theta3' = pi - theta2) and the view's torques (U2', U3') act on the model's joints as
(U2, U3) = (-U3', -U2'): U2' turns the mirrored link 2 (the real link 1) about the body, i.e.
the real theta3 backwards. The joint torques become armature voltages by the current drive
(:func:`~brachiation_mj.robot.motor.drive_voltage`) at every physics step. The TVLQR tracker
aims the tip :data:`~brachiation_mj.control.tvlqr.SEAT_DEPTH` past the bar's axis, away from the
finger (``tvlqr.seat_offset``: the bar into the hook's curl), not at the axis: there the finger
only just misses touching the bar. After T the controller holds the final posture so moved.

From a catch through the dwell both hands hold and the robot is a closed chain: the motors get
:meth:`SwingTracker.hold_voltage` (:mod:`brachiation_mj.control.hold`: least-norm, the body's
gravity torque at the plan's rest posture, zero for the body hanging vertically, and a PD on
the body's angle, critically damped at 20 1/s with the windings' back-EMF braking, as a bare
R i), not the rest of the plan, whose last torque held the motors stalled through the dwell;
before a tilted swing the dwell turns the body into its start
(:meth:`SwingTracker.turn_voltage`, :class:`~brachiation_mj.control.hold.BodyTurn`).
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Sequence

import numpy as np

from brachiation_mj.checks import check_choice
from brachiation_mj.control.choice import DEFAULT_CONTROLLER
from brachiation_mj.control.hold import TURN_TIME, BodyHold, BodyTurn
from brachiation_mj.control.tracking import TrackingController, default_gains
from brachiation_mj.planning.trajectory import Trajectory
from brachiation_mj.robot.motor import drive_voltage
from brachiation_mj.robot.params import PAPER_MOTOR, MotorParams, RobotParams, mirror_state
from brachiation_mj.sim.sensing import Encoder
from brachiation_mj.sim.swing_plans import SwingPlan

#: Controllers the gait can track with.
CONTROLLERS: tuple[str, ...] = ("pd", "tvlqr")


def make_controller(kind: str, trajectory: Trajectory, motor: MotorParams, robot: RobotParams):
    """A controller with ``torque(t, q, qd) -> (U2, U3)`` (N m) in the trajectory's view:
    ``"pd"`` the feed-forward + PD (gains for ``robot``), ``"tvlqr"`` the TVLQR of
    ``control/tvlqr.py`` (linearized on the trajectory's own robot: the mirrored one for hand 1)."""
    kind = check_choice("controller", kind, CONTROLLERS)
    if kind == "pd":
        kp, kd = default_gains(robot)
        return TrackingController(trajectory, motor, kp, kd)
    from brachiation_mj.control import choice, tvlqr

    return choice.make(
        "tvlqr",
        trajectory,
        motor,  # its linearization kept per plan
        hand_target_offset_m=tvlqr.seat_offset(trajectory, tvlqr.SEAT_DEPTH),
    )


class LeanTVLQR:
    """:meth:`TVLQRController.torque <brachiation_mj.control.tvlqr.TVLQRController.torque>` in
    Python floats for the per-step path: the plan's samples, torques and gains as tuples made
    once per plan, the same interpolation, gain step, feedback and envelope clip (equal to the
    controller's bit for bit), no arrays made per step."""

    def __init__(self, controller) -> None:
        t, x, u = controller.samples
        self._t = t.tolist()
        self._x = [tuple(r) for r in x.tolist()]
        self._u = [tuple(r) for r in u.tolist()]
        self._k = [tuple(r) for r in controller.K.reshape(controller.K.shape[0], 12).tolist()]
        self._ff = [tuple(r) for r in controller.ff.tolist()]
        self._n = len(self._t) - 1
        self._dt = controller.gain_step_s
        motor = controller.motor
        self._scale = motor.stall_torque * 1.0  # torque_limits' scale at margin 0
        self._w0 = motor.no_load_speed

    def torque(self, t: float, q1: float, q2: float, q3: float, w1: float, w2: float, w3: float) -> tuple[float, float]:
        """(U2, U3) in N m at time ``t`` (s) of the view's state."""
        tr, n = self._t, self._n
        if t >= tr[-1]:
            x = self._x[-1]
            p1, p2, p3, r1, r2, r3 = x[0], x[1], x[2], 0.0, 0.0, 0.0
            up2, up3 = self._u[-1]
        elif t <= 0.0:
            p1, p2, p3, r1, r2, r3 = self._x[0]
            up2, up3 = self._u[0]
        else:
            i = bisect_right(tr, t) - 1
            w = (t - tr[i]) / (tr[i + 1] - tr[i])
            v = 1.0 - w
            a, b = self._x[i], self._x[i + 1]
            p1, p2, p3 = v * a[0] + w * b[0], v * a[1] + w * b[1], v * a[2] + w * b[2]
            r1, r2, r3 = v * a[3] + w * b[3], v * a[4] + w * b[4], v * a[5] + w * b[5]
            ua, ub = self._u[i], self._u[i + 1]
            up2, up3 = v * ua[0] + w * ub[0], v * ua[1] + w * ub[1]
        j = n if t >= tr[-1] - 1e-9 else max(0, min(n, int(math.floor(t / self._dt + 1e-6))))
        k, f = self._k[j], self._ff[j]
        e1, e2, e3, e4, e5, e6 = q1 - p1, q2 - p2, q3 - p3, w1 - r1, w2 - r2, w3 - r3
        u2 = up2 + ((-k[0] * e1 + -k[1] * e2 + -k[2] * e3 + -k[3] * e4 + -k[4] * e5 + -k[5] * e6) + f[0])
        u3 = up3 + ((-k[6] * e1 + -k[7] * e2 + -k[8] * e3 + -k[9] * e4 + -k[10] * e5 + -k[11] * e6) + f[1])
        s, w0 = self._scale, self._w0
        x2, x3 = w2 / w0, w3 / w0
        u2 = min(max(u2, -s * min(1.0, 1.0 + x2)), s * min(1.0, 1.0 - x2))
        u3 = min(max(u3, -s * min(1.0, 1.0 + x3)), s * min(1.0, 1.0 - x3))
        return u2, u3


class SwingTracker:
    """Voltages (V, ctrl order U2's, U3's) that track ``plan`` for either hand (module docstring).
    ``lean``: a TVLQR controller's torque on the per-step path by :class:`LeanTVLQR` (False: by
    the controller's own ``torque``, the same numbers)."""

    def __init__(
        self, plan: SwingPlan, controller: str = DEFAULT_CONTROLLER, motor: MotorParams = PAPER_MOTOR, lean: bool = True
    ):
        self.plan = plan
        self.motor = motor
        self.mirrored = plan.hand == 1
        self.controller = make_controller(controller, plan.trajectory, motor, plan.view_robot)
        from brachiation_mj.control.tvlqr import TVLQRController

        self._lean = LeanTVLQR(self.controller) if lean and isinstance(self.controller, TVLQRController) else None
        kt = motor.torque_constant  # drive_voltage's constants: i = U / (gear eta Kt), v = R i + Kt gear w
        self._drive = (
            motor.gear_ratio * motor.gear_efficiency * kt,
            motor.stall_current,
            motor.resistance,
            kt * motor.gear_ratio,
            motor.rated_voltage,
        )
        #: The hold after the catch at the plan's rest posture, in the view (control/hold.py).
        self.hold = BodyHold(plan.trajectory.q[-1], plan.view_robot, motor)

    def hold_voltage(self, vq, vqd) -> tuple[float, float]:
        """Voltages (V, ctrl order) of :attr:`hold` at the view's state (vq, vqd)."""
        u = self.hold.torque(vq, vqd)
        return self.hold.voltage((-u[1], -u[0]) if self.mirrored else u)

    def turn_from(self, phi: float, duration: float = TURN_TIME) -> BodyTurn:
        """The dwell's turn of the body from its angle ``phi`` (rad) into this plan's start
        posture (a tilted swing's, :func:`plan_ladder_swing`) in ``duration`` (s)."""
        return BodyTurn(phi, self.plan.trajectory.q[0], self.plan.view_robot, self.motor, duration)

    def turn_voltage(self, turn: BodyTurn, t: float, vq, vqd) -> tuple[float, float]:
        """Voltages (V, ctrl order) of ``turn`` at ``t`` (s) into it, at this view's state (vq, vqd)."""
        u = turn.torque(t, vq, vqd)
        return self.hold.voltage((-u[1], -u[0]) if self.mirrored else u)

    def view_state(self, q, qd) -> tuple[np.ndarray, np.ndarray]:
        """The model's paper-order (q, qd) in the plan's view, angles wrapped to [-pi, pi)
        as :func:`~brachiation_mj.robot.params.mirror_state` wraps them (the hinges are
        unbounded: after a hand-1 swing theta1 and theta3 have turned by 2 pi). A swing stays
        inside (-pi, pi) in every angle: the free arm passes below the shoulder."""
        if self.mirrored:
            return mirror_state(q, qd)
        q = np.asarray(q, dtype=float)
        return (q + math.pi) % (2.0 * math.pi) - math.pi, np.asarray(qd, dtype=float)

    def joint_torque(self, t: float, q, qd) -> np.ndarray:
        """(U2, U3) in N m on the model's joints (shoulder2, shoulder1)."""
        vq, vqd = self.view_state(q, qd)
        u = self.controller.torque(t, vq, vqd)
        if self.mirrored:
            return np.array([-u[1], -u[0]])
        return np.asarray(u, dtype=float)

    def voltage(self, t: float, q, qd) -> np.ndarray:
        """Armature voltages (V) for (shoulder2_motor, shoulder1_motor)."""
        qd = np.asarray(qd, dtype=float)
        return drive_voltage(self.joint_torque(t, q, qd), qd[1:], self.motor)

    def fast_voltage(self, t: float, q: Sequence[float], qd: Sequence[float]) -> tuple[float, float]:
        """:meth:`voltage` for Python-float (q, qd), the gait's per-step path: the same view map
        (mirror_state's formulas) and current drive (drive_voltage's) in scalar arithmetic."""
        t1, t2, t3 = q
        w1, w2, w3 = qd
        two_pi, pi = 2.0 * math.pi, math.pi
        if self.mirrored:
            phi2, phi3 = t1 + t2 + t3, t1 + t3
            n1 = phi2 - pi
            vq = ((n1 + pi) % two_pi - pi, ((t1 + pi) - phi3 + pi) % two_pi - pi, ((phi3 - n1) + pi) % two_pi - pi)
            vqd = (w1 + w2 + w3, w1 - (w1 + w3), (w1 + w3) - (w1 + w2 + w3))
        else:
            vq = ((t1 + pi) % two_pi - pi, (t2 + pi) % two_pi - pi, (t3 + pi) % two_pi - pi)
            vqd = (w1, w2, w3)
        if self._lean is not None:
            u = self._lean.torque(t, vq[0], vq[1], vq[2], vqd[0], vqd[1], vqd[2])
        else:
            u = self.controller.torque(t, np.array(vq), np.array(vqd)).tolist()
        u2, u3 = (-u[1], -u[0]) if self.mirrored else (u[0], u[1])
        m = self._drive
        out = []
        for u_j, w in ((u2, w2), (u3, w3)):
            cur = min(max(u_j / m[0], -m[1]), m[1])
            v = m[2] * cur + m[3] * w
            out.append(min(max(v, -m[4]), m[4]))
        return out[0], out[1]

    def view_angles(self, q) -> np.ndarray:
        """The model's paper-order angles (rad) in the plan's view (:meth:`view_state`'s)."""
        return self.view_state(q, np.zeros(3))[0]

    def sensed_voltage(self, t: float, q_read, encoder: Encoder) -> np.ndarray:
        """Voltages (V) from encoder readings ``q_read`` of the model's angles (paper order):
        mapped into the plan's view, the velocity estimated there by ``encoder`` (relative to
        the plan, :class:`~brachiation_mj.sim.sensing.Encoder`), the view's torques mapped
        back and driven at the estimated joint rates. The controller sees nothing else."""
        vq, vqd = encoder.estimate(t, self.view_angles(q_read))
        u = np.asarray(self.controller.torque(t, vq, vqd), dtype=float)
        if self.mirrored:  # view rates (w1 + w2 + w3, -w3, -w2)
            return drive_voltage(np.array([-u[1], -u[0]]), np.array([-vqd[2], -vqd[1]]), self.motor)
        return drive_voltage(u, vqd[1:], self.motor)


_TRACKERS: dict[tuple, tuple[Trajectory, SwingTracker]] = {}


def tracker_for(
    plan: SwingPlan, controller: str = DEFAULT_CONTROLLER, motor: MotorParams = PAPER_MOTOR
) -> SwingTracker:
    """The :class:`SwingTracker` of ``plan``, made once per plan and process (a tracker keeps no
    state; a TVLQR tracker's Riccati recursion is solved once per plan, not once per swing)."""
    key = (id(plan.trajectory), plan.hand, controller, motor)
    hit = _TRACKERS.get(key)
    if hit is None or hit[0] is not plan.trajectory:
        tracker = SwingTracker(plan, controller, motor)
        _TRACKERS[key] = (plan.trajectory, tracker)
        return tracker
    return hit[1]


def clear_tracker_cache() -> None:
    """Forget every tracker :func:`tracker_for` made."""
    _TRACKERS.clear()


__all__ = ["CONTROLLERS", "LeanTVLQR", "SwingTracker", "clear_tracker_cache", "make_controller", "tracker_for"]
