"""A swing controller that recovers from shoves: it aborts an approach that will hit a bar,
swings back in a launch shape and launches the plan again from rest at a back apex.

:class:`RecoveryController` wraps a plan-tracking controller (``voltage(t, q, qd)``,
``planned(t)``, ``reset()``, ``motor``, ``trajectory``: TVLQR; the plan must start at rest) and
runs in one of two modes.

**Tracking.** The wrapped controller tracks the plan, its clock started at the launch (the
episode's start, or a later launch). While the plan's time is at least :data:`GUARD_FROM_S`, an
:class:`ArrivalGuard` predicts the hand's arrival every :data:`GUARD_EVERY` control steps: it
rolls its own copy of the nominal model (contacts off) forward :data:`GUARD_HORIZON_S` under the
wrapped controller and reports a wrong touch when, before hook2_tip enters the grasp (within
the capture radius of bar_target's axis, slower than the grasp speed), arm 2 or the torso comes
within :data:`GUARD_CLEARANCE_M` of a bar, or the hook of bar_rear or bar_pivot. A predicted
wrong touch aborts the approach. So does a swing that turns back (theta1
:data:`~brachiation_mj.suite.swing.MISS_SWING_RAD` below its largest value since the launch),
and a hand still not grasped :data:`HOVER_S` after the plan's end (the hook resting on the bar
outside the capture radius).

**Recovery.** The shoulders follow a :class:`Maneuver`: a quintic from one shape (theta2,
theta3) to another, plus an optional bump, held by a PD (:data:`FOLD_KP`, :data:`FOLD_KD`,
the reference's rate fed forward; the torque inside the motor's envelope, through the current
drive). The target is the launch shape s_L, the plan's start posture with arm 2 turned
:data:`LAUNCH_ARM_OFFSET_RAD` forward: held in s_L the body swings as one pendulum whose hook
passes bar_rear 4 cm off, and at rest at its back apex it is the plan's start but for that turn
and theta1. TVLQR from there grasps for theta1 from 0.10 rad behind to 0.05 rad ahead of the
plan's start (an energy window of 0.26 J). Going into the hanging shape instead (arm 2 along
the body, :data:`HANG_THETA2_RAD`) keeps every part clear of the bars when the swing has too
much or too little energy for s_L; while hanging, the reference carries the torso offset of
:func:`~brachiation_mj.control.swing_energy.energy_offset` with the setpoint E* the launch
posture's energy plus :data:`HANG_ENERGY_MARGIN_J`. E is the full mechanical energy, which the
torso's own motion swings by about 0.5 J within a swing: the hanging swing settles into one
cycle whose back apexes carry about 0.53 J more than the launch posture, from above and from
below (a body hanging nearly still is pumped up to it within three swings). From there the
planner's folds into s_L land in the launch window.

The moves are chosen by a :class:`RecoveryPlanner`, which plays candidates on the guard's model
and scores each by theta1 at the first back apex after it (its distance from the launch
window's centre; a candidate that brings a part to a bar is discarded): at the abort, folds
into s_L (:data:`FOLD_TIMES_S`, bumps :data:`FOLD_AMPLITUDES_RAD`) or into the hanging shape;
at each back apex that does not launch, from s_L a pumping bump (:data:`PUMP_AMPLITUDES_RAD`
after :data:`PUMP_DELAYS_S`) or the hang, from the hang a fold into s_L or more hanging. The
plan is launched again from its start (the wrapped controller's clock restarted) at a back
apex in s_L whose theta1 is within :data:`LAUNCH_WINDOW_RAD` of the plan's start, the
shoulders within :data:`LAUNCH_SHAPE_TOL_RAD` and :data:`LAUNCH_RATE_TOL` of s_L at rest.

With no abort the controller is the wrapped controller exactly. Its limits: an approach aborted
late can fold into the hang with little energy left, and the offset, which scales with link
1's rate, pumps a body hanging nearly at rest slowly; the offset does not brake a swing with
more energy than its cycle's faster than the hook friction does (measured figures:
docs/benchmarks.md).
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from brachiation_mj.checks import check_nonnegative, check_positive
from brachiation_mj.control.swing_energy import energy_offset
from brachiation_mj.errors import ParameterError
from brachiation_mj.mjcf.conventions import JOINTS
from brachiation_mj.mjcf.hands import CAPTURE_RADIUS, MAX_GRASP_SPEED
from brachiation_mj.robot.dynamics import total_energy
from brachiation_mj.robot.motor import drive_voltage, torque_limits
from brachiation_mj.robot.params import DT

#: Plan time (s) from which the guard predicts the arrival.
GUARD_FROM_S: float = 0.3
#: Control steps between two predictions.
GUARD_EVERY: int = 5
#: How far ahead (s) the guard predicts.
GUARD_HORIZON_S: float = 0.1
#: A part other than the hook this near a bar (m) counts as touching it.
GUARD_CLEARANCE_M: float = 0.002
#: Time (s) after the plan's end at which a hand not yet grasped is pulled away.
HOVER_S: float = 0.1
#: theta2 (rad) of the launch shape beyond the plan's start: arm 2 turned forward, its hook 4 cm
#: from bar_rear.
LAUNCH_ARM_OFFSET_RAD: float = 0.15
#: The back apex's theta1 (rad) from the plan's start (low, high) within which the plan is launched.
LAUNCH_WINDOW_RAD: tuple[float, float] = (-0.09, 0.045)
#: A planned apex this near (rad) the window's centre is good enough.
LAUNCH_TARGET_RAD: float = 0.04
#: Largest shoulder angle error (rad) from the launch shape at a launch.
LAUNCH_SHAPE_TOL_RAD: float = 0.1
#: Largest shoulder rate (rad/s) at a launch.
LAUNCH_RATE_TOL: float = 1.0
#: Durations (s) of the fold candidates after an abort.
FOLD_TIMES_S: tuple[float, ...] = (0.3, 0.45, 0.6)
#: theta2 bumps (rad) of the fold candidates.
FOLD_AMPLITUDES_RAD: tuple[tuple[float, float], ...] = ((0.0, 0.0), (-0.8, 0.0), (0.8, 0.0), (0.0, 0.5), (0.0, -0.5))
#: Duration (s) of a pumping move from the launch shape and back.
PUMP_TIME_S: float = 0.5
#: Delays (s) from the back apex of the pumping candidates.
PUMP_DELAYS_S: tuple[float, ...] = (0.0, 0.2, 0.4, 0.6)
#: theta2 bumps (rad) of the pumping candidates.
PUMP_AMPLITUDES_RAD: tuple[tuple[float, float], ...] = ((1.5, 0.7), (1.5, -0.7), (0.0, 0.7), (0.0, -0.7))
#: theta2 (rad) of the hanging shape: arm 2 along the body (theta3 as at the plan's start).
HANG_THETA2_RAD: float = 0.0
#: The score (rad) of a safe move into the hanging shape: chosen when no move into the launch
#: shape brings the apex nearer the window's centre.
HANG_COST_RAD: float = 0.15
#: How long (s) after a candidate's end its back apex is looked for.
PLAN_HORIZON_S: float = 1.4
#: The hanging body's energy is steered to the launch posture's energy plus this (J).
HANG_ENERGY_MARGIN_J: float = 0.05
#: Shoulder stiffness (N m/rad) of the recovery.
FOLD_KP: float = 10.0
#: Shoulder damping (N m s/rad) of the recovery.
FOLD_KD: float = 0.5

_TRACKING, _RECOVERING = "tracking", "recovering"
_BARS = ("bar_rear", "bar_pivot", "bar_target")
_PARTS = ("arm2_collision", "torso_collision")


class ArrivalGuard:
    """The hand's arrival predicted on the nominal model (module docstring): :meth:`wrong_touch`."""

    def __init__(self, horizon_s: float = GUARD_HORIZON_S, dt: float = DT, clearance_m: float = GUARD_CLEARANCE_M):
        from brachiation_mj.suite.swing import get_model_and_assets

        self.dt = check_positive("dt", dt)
        self.steps = max(1, int(round(check_positive("horizon_s", horizon_s) / self.dt)))
        self.clearance_m = check_nonnegative("clearance_m", clearance_m)
        m = mujoco.MjModel.from_xml_string(*get_model_and_assets())
        m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
        m.opt.timestep = self.dt
        self.model, self.data = m, mujoco.MjData(m)
        self.qpos_index = [int(m.joint(n).qposadr[0]) for n in JOINTS]
        self.qvel_index = [int(m.joint(n).dofadr[0]) for n in JOINTS]
        geom = lambda n: int(m.geom(n).id)  # noqa: E731
        self._pairs = [(geom(p), geom(b)) for p in _PARTS for b in _BARS]
        self._pairs += [(geom("hook2"), geom(b)) for b in ("bar_rear", "bar_pivot")]
        self._tip = int(m.site("hook2_tip").id)
        self._target_geom = geom("bar_target")

    def set_state(self, q, qd) -> None:
        """The model's state set to (q, qd) (paper order), its kinematics computed."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.qpos[self.qpos_index] = q
        d.qvel[self.qvel_index] = qd
        mujoco.mj_forward(m, d)

    def touching(self) -> bool:
        """True when, at the model's current kinematics, a part other than the hook is within
        the clearance of a bar, or the hook of bar_rear or bar_pivot."""
        m, d = self.model, self.data
        return any(mujoco.mj_geomDistance(m, d, g1, g2, 0.05, None) < self.clearance_m for g1, g2 in self._pairs)

    def wrong_touch(self, t: float, q, qd, controller) -> bool:
        """True when ``controller`` (``voltage(t, q, qd)``), from (q, qd) at its time ``t``,
        brings a part other than the hook to a bar (or the hook to a wrong bar) within the
        horizon before the hook enters the grasp."""
        m, d = self.model, self.data
        self.set_state(q, qd)
        axis = d.geom_xpos[self._target_geom]
        prev = d.site_xpos[self._tip].copy()
        for k in range(self.steps):
            qk = d.qpos[self.qpos_index].copy()
            vk = d.qvel[self.qvel_index].copy()
            d.ctrl[:] = controller.voltage(t + k * self.dt, qk, vk)
            mujoco.mj_step(m, d)
            mujoco.mj_kinematics(m, d)
            if self.touching():
                return True
            tip = d.site_xpos[self._tip]
            r = tip - axis
            if math.hypot(r[0], r[2]) <= CAPTURE_RADIUS and np.linalg.norm(tip - prev) / self.dt <= MAX_GRASP_SPEED:
                return False
            prev = tip.copy()
        return False


def quintic(s: float) -> tuple[float, float]:
    """The rest-to-rest quintic blend b(s) and db/ds at ``s`` (clipped to [0, 1])."""
    s = min(max(s, 0.0), 1.0)
    return s**3 * (10.0 - 15.0 * s + 6.0 * s * s), 30.0 * s * s * (1.0 - s) ** 2


def bump(s: float) -> tuple[float, float]:
    """The rest-to-rest bump 16 s^2 (1 - s)^2 (1 at s = 1/2) and its derivative at ``s`` (0 outside [0, 1])."""
    if s <= 0.0 or s >= 1.0:
        return 0.0, 0.0
    return 16.0 * s * s * (1.0 - s) ** 2, 32.0 * s * (1.0 - s) * (1.0 - 2.0 * s)


@dataclasses.dataclass(frozen=True)
class Maneuver:
    """One shoulder move of the recovery: from ``start_shape`` (theta2, theta3 in rad) into
    ``end_shape`` (None: the launch shape) along a quintic, plus a bump of ``amplitude`` (rad,
    on theta2 and theta3), from ``start_s`` (s) for ``duration_s`` (s); held at ``start_shape``
    before, at the end shape after."""

    start_s: float
    duration_s: float
    start_shape: tuple[float, float]
    amplitude: tuple[float, float] = (0.0, 0.0)
    end_shape: tuple[float, float] | None = None

    def reference(self, t: float, launch_shape: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The shoulders' reference (rad) and its rate (rad/s) at ``t`` (s)."""
        s = (t - self.start_s) / self.duration_s
        b, db = quintic(s)
        h, dh = bump(s)
        a = np.asarray(self.start_shape, dtype=float)
        d = (launch_shape if self.end_shape is None else np.asarray(self.end_shape, dtype=float)) - a
        ref = a + b * d
        amp = np.asarray(self.amplitude, dtype=float)
        ref = ref + amp * h
        rate = (db * d + amp * dh) / self.duration_s
        return ref, rate

    def end_s(self) -> float:
        """The time the move ends (s): ``start_s + duration_s``."""
        return self.start_s + self.duration_s


def shape_voltage(ref: np.ndarray, rate: np.ndarray, qd, q, motor, excess_j: float | None = None) -> np.ndarray:
    """Armature voltages (V) of the recovery's PD on the shoulders toward ``ref`` (rad) moving at
    ``rate`` (rad/s), inside the motor's envelope, through the current drive; with ``excess_j``
    (the energy in J above the hanging target) the reference carries the
    :func:`~brachiation_mj.control.swing_energy.energy_offset` that brakes or pumps the swing."""
    if excess_j is not None:
        ref = ref + energy_offset(excess_j, float(qd[0]))
    u = FOLD_KP * (ref - q[1:]) - FOLD_KD * (qd[1:] - rate)
    lo, hi = torque_limits(qd[1:], motor)
    return drive_voltage(np.clip(u, lo, hi), qd[1:], motor)


class RecoveryPlanner:
    """Chooses a :class:`Maneuver` by playing candidates on the nominal model (contacts off,
    the :class:`ArrivalGuard`'s model): the first back apex after each candidate's end is
    scored by theta1's distance to the launch window's centre; a candidate that brings a part
    to a bar, or has no such apex within :data:`PLAN_HORIZON_S`, is discarded."""

    def __init__(
        self, guard: ArrivalGuard, launch_shape: np.ndarray, launch_theta1: float, motor, launch_energy_j: float, robot
    ) -> None:
        self.guard = guard
        self.launch_energy_j = launch_energy_j
        self.robot = robot
        self.launch_shape = launch_shape
        self.launch_theta1 = launch_theta1
        self.motor = motor

    def score(self, maneuver: Maneuver, t: float, q, qd) -> tuple[float, float]:
        """(distance of the apex's theta1 from the window's centre in rad, its time in s), inf
        for a discarded candidate."""
        g = self.guard
        m, d = g.model, g.data
        g.set_state(q, qd)
        prev_w = float(qd[0])
        steps = int(round((maneuver.end_s() - t + PLAN_HORIZON_S) / g.dt))
        for k in range(steps):
            tk = t + k * g.dt
            qk = d.qpos[g.qpos_index].copy()
            vk = d.qvel[g.qvel_index].copy()
            if tk >= maneuver.end_s() and prev_w < 0.0 <= vk[0] and qk[0] < 0.0:
                if maneuver.end_shape is not None:
                    return HANG_COST_RAD, tk
                return abs(qk[0] - self.launch_theta1), tk
            prev_w = float(vk[0])
            ref, rate = maneuver.reference(tk, self.launch_shape)
            d.ctrl[:] = shape_voltage(ref, rate, vk, qk, self.motor, self.excess(maneuver, qk, vk))
            mujoco.mj_step(m, d)
            mujoco.mj_kinematics(m, d)
            if g.touching():
                return math.inf, math.inf
        return math.inf, math.inf

    def excess(self, maneuver: Maneuver, q, qd) -> float | None:
        """The energy (J) above :attr:`launch_energy_j` plus :data:`HANG_ENERGY_MARGIN_J` while
        ``maneuver`` goes to the hanging shape (negative below it), else None: the launch shape
        is held without the offset."""
        if maneuver.end_shape is None:
            return None
        return float(total_energy(q, qd, self.robot)) - self.launch_energy_j - HANG_ENERGY_MARGIN_J

    def choose(self, candidates, t: float, q, qd) -> Maneuver:
        """The best of ``candidates``: the earliest whose apex is within
        :data:`LAUNCH_TARGET_RAD` of the centre, else the nearest (the first if none has an apex)."""
        scored = [(self.score(c, t, q, qd), i, c) for i, c in enumerate(candidates)]
        good = [(ts, i, c) for (dist, ts), i, c in scored if dist <= LAUNCH_TARGET_RAD]
        if good:
            return min(good, key=lambda x: (x[0], x[1]))[2]
        return min(scored, key=lambda x: (x[0][0], x[1]))[2]


class RecoveryController:
    """``controller`` on its plan, aborting a failing approach and launching the plan again
    from the launch shape (module docstring)."""

    def __init__(self, controller, guard: bool = True) -> None:
        from brachiation_mj.suite.swing import MISS_SWING_RAD

        self.controller = controller
        self.guard = ArrivalGuard()
        self.use_guard = bool(guard)
        trajectory = controller.trajectory
        self.robot = trajectory.robot
        self.plan_end_s = float(trajectory.t[-1])
        q0 = np.asarray(trajectory.q[0], dtype=float)
        if np.any(np.abs(np.asarray(trajectory.qd[0], dtype=float)) > 1e-9):
            raise ParameterError("the plan must start at rest to be launched again")
        self.plan_start = q0.copy()
        self.launch_shape = q0[1:] + np.array([LAUNCH_ARM_OFFSET_RAD, 0.0])
        lo, hi = LAUNCH_WINDOW_RAD
        self.launch_theta1 = float(q0[0] + 0.5 * (lo + hi))
        self.hang_shape = (HANG_THETA2_RAD, float(q0[2]))
        q_l = np.array([self.launch_theta1, *self.launch_shape])
        launch_energy = float(total_energy(q_l, np.zeros(3), self.robot))
        self.planner = RecoveryPlanner(
            self.guard, self.launch_shape, self.launch_theta1, controller.motor, launch_energy, self.robot
        )
        self._miss = MISS_SWING_RAD
        self.reset()

    @property
    def motor(self):
        """The wrapped controller's motor."""
        return self.controller.motor

    @property
    def trajectory(self):
        """The wrapped controller's plan."""
        return self.controller.trajectory

    @property
    def tracking(self) -> bool:
        """True while the wrapped controller tracks the plan."""
        return self._mode == _TRACKING

    @property
    def launches(self) -> int:
        """Launches of the plan so far (1: the episode's start)."""
        return self._launches

    @property
    def aborts(self) -> int:
        """Approaches aborted so far."""
        return self._aborts

    @property
    def maneuver(self) -> Maneuver | None:
        """The recovery's current shoulder move (None while tracking)."""
        return self._maneuver

    def planned(self, t: float):
        """The plan at ``t`` (s) on the current launch's clock."""
        return self.controller.planned(t - self._offset)

    def reset(self) -> None:
        """Start a new episode on the plan: tracking from its first launch, no time offset, no abort
        or manoeuvre so far; and reset ``controller``."""
        self._mode = _TRACKING
        self._offset = 0.0
        self._launches = 1
        self._aborts = 0
        self._steps = 0
        self._theta1_max = -math.inf
        self._maneuver: Maneuver | None = None
        self._prev_w1 = 0.0
        self.controller.reset()

    def _should_abort(self, t: float, q: np.ndarray, qd: np.ndarray) -> bool:
        tp = t - self._offset
        self._theta1_max = max(self._theta1_max, float(q[0]))
        if q[0] < self._theta1_max - self._miss or tp > self.plan_end_s + HOVER_S:
            return True
        if self.use_guard and tp >= GUARD_FROM_S and self._steps % GUARD_EVERY == 0:
            return self.guard.wrong_touch(tp, q, qd, self.controller)
        return False

    def _abort(self, t: float, q: np.ndarray, qd: np.ndarray) -> None:
        self._mode = _RECOVERING
        self._aborts += 1
        self._prev_w1 = float(qd[0])
        shape = (float(q[1]), float(q[2]))
        cands = [Maneuver(t, dur, shape, a) for dur in FOLD_TIMES_S for a in FOLD_AMPLITUDES_RAD]
        cands += [Maneuver(t, dur, shape, end_shape=self.hang_shape) for dur in FOLD_TIMES_S]
        self._maneuver = self.planner.choose(cands, t, q, qd)

    def _replan(self, t: float, q: np.ndarray, qd: np.ndarray) -> None:
        assert self._maneuver is not None
        if self._maneuver.end_shape is not None:  # hanging: fold into the launch shape, or hang on
            hang = self._maneuver.end_shape
            cands = [Maneuver(t + d, dur, hang) for d in PUMP_DELAYS_S for dur in FOLD_TIMES_S]
            cands.append(Maneuver(t, PUMP_TIME_S, hang, end_shape=hang))
        else:
            shape = (float(self.launch_shape[0]), float(self.launch_shape[1]))
            cands = [Maneuver(t, PUMP_TIME_S, shape)]
            cands += [Maneuver(t + d, PUMP_TIME_S, shape, a) for d in PUMP_DELAYS_S for a in PUMP_AMPLITUDES_RAD]
            cands += [Maneuver(t + d, FOLD_TIMES_S[-1], shape, end_shape=self.hang_shape) for d in PUMP_DELAYS_S[:2]]
        self._maneuver = self.planner.choose(cands, t, q, qd)

    def _at_back_apex(self, qd: np.ndarray) -> bool:
        at = self._prev_w1 < 0.0 <= qd[0]
        self._prev_w1 = float(qd[0])
        return at

    def _launch_ready(self, q: np.ndarray, qd: np.ndarray) -> bool:
        lo, hi = LAUNCH_WINDOW_RAD
        return (
            lo <= q[0] - self.plan_start[0] <= hi
            and bool(np.all(np.abs(q[1:] - self.launch_shape) <= LAUNCH_SHAPE_TOL_RAD))
            and bool(np.all(np.abs(qd[1:]) <= LAUNCH_RATE_TOL))
        )

    def voltage(self, t: float, q, qd) -> np.ndarray:
        """Voltages (V) at ``t`` (s) for the read state (q, qd), paper order."""
        q = np.asarray(q, dtype=float)
        qd = np.asarray(qd, dtype=float)
        self._steps += 1
        if self._mode == _TRACKING and self._should_abort(t, q, qd):
            self._abort(t, q, qd)
        elif self._mode == _RECOVERING and self._at_back_apex(qd) and q[0] < 0.0:
            assert self._maneuver is not None
            if t >= self._maneuver.end_s():
                if self._launch_ready(q, qd):
                    self._mode = _TRACKING
                    self._offset = t
                    self._launches += 1
                    self._theta1_max = -math.inf
                    self._maneuver = None
                else:
                    self._replan(t, q, qd)
        if self._mode == _TRACKING:
            return self.controller.voltage(t - self._offset, q, qd)
        assert self._maneuver is not None
        ref, rate = self._maneuver.reference(t, self.launch_shape)
        return shape_voltage(ref, rate, qd, q, self.motor, self.planner.excess(self._maneuver, q, qd))


__all__ = [
    "ArrivalGuard",
    "FOLD_AMPLITUDES_RAD",
    "FOLD_KD",
    "FOLD_KP",
    "FOLD_TIMES_S",
    "GUARD_CLEARANCE_M",
    "GUARD_EVERY",
    "GUARD_FROM_S",
    "GUARD_HORIZON_S",
    "HANG_COST_RAD",
    "HANG_ENERGY_MARGIN_J",
    "HANG_THETA2_RAD",
    "HOVER_S",
    "LAUNCH_ARM_OFFSET_RAD",
    "LAUNCH_RATE_TOL",
    "LAUNCH_SHAPE_TOL_RAD",
    "LAUNCH_TARGET_RAD",
    "LAUNCH_WINDOW_RAD",
    "Maneuver",
    "PLAN_HORIZON_S",
    "PUMP_AMPLITUDES_RAD",
    "PUMP_DELAYS_S",
    "PUMP_TIME_S",
    "RecoveryController",
    "RecoveryPlanner",
    "bump",
    "quintic",
    "shape_voltage",
]
