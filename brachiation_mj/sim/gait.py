"""The gait: brachiating a whole ladder hand over hand with the planned swings, both arms.

:func:`run_gait` runs the traversal of :mod:`brachiation_mj.sim.traversal` on the free dcmotor
model: hang on both hands (hand 1 on bar 1, hand 2 just letting go of bar 0, as the swing task
starts); track the swing of the free hand to the bar after next; catch it; hold both for the
dwell (0.1 s); let go with the rear hand; and so on to the last bar.

**Plans** come from :func:`plan_swing`, the one place that asks the planner for the swing of
a hand across a gap, in the view of the *holding* hand: a hand-2 swing is the paper's problem
(link 1 holds, ``PAPER_ROBOT``), a hand-1 swing the same problem for the mirrored robot
(``PAPER_ROBOT.mirrored()``: link 2 holds, other masses, COMs and inertias, so another T).
Plans are cached in the process, keyed by (hand, gap, body tilts, robot, motor). The gait asks
through :func:`plan_ladder_swing`: from the hanging posture, or where that has no motor-feasible
swing, from the body turned by one of :data:`TILTS`; the dwell before such a swing is
:data:`~brachiation_mj.control.hold.TURN_TIME` longer and turns the body into its start
(:class:`~brachiation_mj.control.hold.BodyTurn`, :meth:`SwingTracker.turn_voltage`).

**Tracking** (:class:`SwingTracker`): the controller (``"pd"``: the paper's feed-forward + PD of
:mod:`brachiation_mj.control.tracking`, gains from the view's robot; ``"tvlqr"`` once
``control/tvlqr.py`` lands) works in the plan's view. For a hand-1 swing the measured state is
mapped with :func:`~brachiation_mj.robot.params.mirror_state` (theta1' = phi2 - pi,
theta2' = pi - theta3, theta3' = pi - theta2) and the view's torques (U2', U3') act on the
model's joints as (U2, U3) = (-U3', -U2'): U2' turns the mirrored link 2 (the real link 1)
about the body, i.e. the real theta3 backwards. The joint torques become armature voltages by
the current drive (:func:`~brachiation_mj.robot.motor.drive_voltage`) at every physics step.
The TVLQR tracker aims the tip :data:`~brachiation_mj.control.tvlqr.SEAT_DEPTH` past the
bar's axis, away from the finger (``tvlqr.seat_offset``: the bar into the hook's curl), not at
the axis: there the finger only just misses touching the bar. Until the catch the controller
tracks (after T it holds the final posture so moved); from the catch through the dwell both
hands hold and the robot is a closed chain: the motors get
:meth:`SwingTracker.hold_voltage` (:mod:`brachiation_mj.control.hold`: least-norm, the body's
gravity torque at the plan's rest posture, zero for the body hanging vertically, and a PD on
the body's angle, critically damped at 20 1/s with the windings' back-EMF braking, as a bare
R i; from the encoder's estimate under a scenario), not the rest of the plan, whose last torque
held the motors stalled through the dwell.

**Energy** (:mod:`brachiation_mj.sim.energy`): per swing the electrical energy both motors draw
from the supply (V I dt, copper losses included, no regeneration) and their positive
mechanical work, from the hand's letting go to its catch; for the traversal, the electrical
energy of the whole run (dwells included) and the cost of transport E / (m g d), d the
distance from bar 1 to the front bar held, m the robot's mass.
"""

from __future__ import annotations

import copy
import math
import time
from bisect import bisect_right
from dataclasses import dataclass
from typing import Callable

import mujoco
import numpy as np

from brachiation_mj._checks import Progress, check_choice, check_nonnegative, check_positive, check_seed, report
from brachiation_mj.control.choice import DEFAULT_CONTROLLER
from brachiation_mj.control.hold import TURN_TIME, BodyHold, BodyTurn
from brachiation_mj.control.tracking import TrackingController, default_gains
from brachiation_mj.errors import BrachiationError, ParameterError
from brachiation_mj.mjcf import free
from brachiation_mj.mjcf.conventions import ACTUATORS, to_paper
from brachiation_mj.mjcf.hands import CAPTURE_RADIUS, MAX_GRASP_SPEED
from brachiation_mj.mjcf.ladder import Ladder
from brachiation_mj.planning.trajectory import Trajectory
from brachiation_mj.robot.motor import drive_voltage
from brachiation_mj.robot.params import (INITIAL_POSTURE, PAPER_MOTOR, PAPER_ROBOT, MotorParams,
                                         RobotParams, bar_spacing, mirror_state)
from brachiation_mj.robot.postures import hanging_posture
from brachiation_mj.sim import scenario as sc
from brachiation_mj.sim import traversal as tv
from brachiation_mj.sim.energy import cost_of_transport
from brachiation_mj.sim.sensing import VELOCITY_FILTER_TAU, DelayLine, Encoder

#: Controllers the gait can track with.
CONTROLLERS: tuple[str, ...] = ("pd", "tvlqr")
#: The start noise of the swing task (rad, rad/s): the same draws for the same seed.
ANGLE_NOISE: float = math.radians(1.0)
VELOCITY_NOISE: float = math.radians(3.0)
#: Spacings within this (m) of the regular one count as regular (plans shared).
_REGULAR_TOL = 1e-9
#: Cost of transport of the hardware robots, as their papers report it (see the README).
RICMONK_COST_OF_TRANSPORT: float = 0.276
ACROMONK_COST_OF_TRANSPORT: float = 0.336


class NoFeasibleSwing(BrachiationError, RuntimeError):
    """The planner found no motor-feasible swing for a gap (or cannot plan it yet)."""


@dataclass(frozen=True)
class SwingPlan:
    """A planned swing of ``hand`` in the holding hand's view (``view_robot``)."""

    hand: int
    spacing_m: float
    height_m: float
    trajectory: Trajectory
    view_robot: RobotParams
    T: float
    effort_n2m2s: float
    feasible: bool
    plan_time_s: float  # wall time of the planner (0 when cached)
    plan_cpu_time_s: float = 0.0  # its CPU time (0 when cached)
    tilt_start_rad: float = 0.0  # the body's turn from the vertical at the start (planning.gaps)
    tilt_end_rad: float = 0.0  # and at the end


_PLANS: dict[tuple, SwingPlan] = {}


def view_robot(hand: int, robot: RobotParams = PAPER_ROBOT) -> RobotParams:
    """The robot as the planner sees it for a swing of ``hand``: ``robot`` for hand 2 (link 1
    holds), ``robot.mirrored()`` for hand 1 (link 2 holds)."""
    return robot if hand == 2 else robot.mirrored()


def _check_hand(hand) -> int:
    if isinstance(hand, bool) or hand not in (1, 2):
        raise ParameterError(f"hand must be 1 or 2, got {hand!r}")
    return int(hand)


def plan_swing(hand: int, spacing: float | None = None, height: float = 0.0, *,
               spacing_rear: float | None = None, height_rear: float = 0.0,
               tilt_start: float = 0.0, tilt_end: float = 0.0,
               robot: RobotParams = PAPER_ROBOT, motor: MotorParams = PAPER_MOTOR) -> SwingPlan:
    """The least-effort motor-feasible swing of ``hand`` from the bar ``spacing_rear`` behind
    (``height_rear`` above) the holding bar to the bar ``spacing`` ahead (``height`` above), in
    the holding hand's view; spacings default to the regular X = 2 l1 sin 25 deg (m).
    ``tilt_start``/``tilt_end`` (rad): the body turned from the vertical at either end
    (:mod:`brachiation_mj.planning.gaps`; :func:`plan_ladder_swing` chooses them).

    The one call into the planner: the least-effort swing (``T="auto"``) of
    :func:`brachiation_mj.planning.plan_cache.plan` for ``hand`` at the regular gap; any other
    gap (spacings and heights (rear, front) about the holding bar) is planned from that swing
    by :func:`~brachiation_mj.planning.plan_cache.plan_near` (two solves; ``solve("auto")``
    only where they fail). Both behind the on-disk plan cache: a repeated traversal plans
    nothing. An infeasible swing raises :class:`NoFeasibleSwing` naming the gap
    and why. Cached per process too.
    """
    from brachiation_mj.planning import plan_cache

    hand = _check_hand(hand)
    x0 = bar_spacing(robot)
    spacing = x0 if spacing is None else spacing
    spacing_rear = x0 if spacing_rear is None else spacing_rear
    for name, value in (("spacing", spacing), ("spacing_rear", spacing_rear)):
        check_positive(name, value)
    for name, value in (("height", height), ("height_rear", height_rear)):
        if not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ParameterError(f"{name} must be a finite number (m), got {value!r}")
    from brachiation_mj.planning.gaps import TILT_LIMIT

    for name, value in (("tilt_start", tilt_start), ("tilt_end", tilt_end)):
        if (isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value)
                or abs(value) > TILT_LIMIT):
            raise ParameterError(f"{name} must be a finite number within +-{TILT_LIMIT} rad, got {value!r}")
    tilt_start, tilt_end = float(tilt_start) + 0.0, float(tilt_end) + 0.0
    key = _plan_key(hand, spacing, height, spacing_rear, height_rear, robot, motor, tilt_start, tilt_end)
    if key in _PLANS:
        return _cached(_PLANS[key])
    view = view_robot(hand, robot)
    regular = (abs(spacing - x0) <= _REGULAR_TOL and abs(spacing_rear - x0) <= _REGULAR_TOL
               and height == 0.0 and height_rear == 0.0 and tilt_start == 0.0 and tilt_end == 0.0)
    if not regular:  # the regular gap's swing first: the start of this one
        base = plan_swing(hand, robot=robot, motor=motor)
        base_key = plan_cache.key_for("auto", robot=robot, motor=motor, hand=hand, spacing=(x0, x0),
                                      height=(0.0, 0.0))
    start, cpu_start = time.perf_counter(), time.process_time()
    try:
        if regular:
            res = plan_cache.plan("auto", robot=robot, motor=motor, hand=hand, spacing=(x0, x0), height=(0.0, 0.0))
        else:  # from the regular gap's swing (two solves), solve("auto") only where that fails
            res = plan_cache.plan_near(base.trajectory, base_key, robot=robot, motor=motor, hand=hand,
                                       spacing=(float(spacing_rear), float(spacing)),
                                       height=(float(height_rear), float(height)),
                                       tilt=(tilt_start, tilt_end))
    except ParameterError as exc:  # no hanging posture reaches this gap
        raise NoFeasibleSwing(
            f"no swing of hand {hand} across the gap of {spacing:.5f} m, {height:+.4f} m "
            f"(rear bar {spacing_rear:.5f} m behind, {height_rear:+.4f} m{_tilts(tilt_start, tilt_end)}): "
            f"{exc}") from exc
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu_start
    if not res.feasible:
        fig = res.figures
        if fig.get("least_violation_nm") is not None:
            why = f"the least envelope violation is {fig['least_violation_nm']:.4g} N m"
        else:  # a converged swing that fails the checks between the collocation points
            def g(key: str) -> str:
                v = fig.get(key)
                return f"{v:.4g}" if isinstance(v, (int, float)) else str(v)

            why = (f"the best swing found (T {float(res.T):.3f} s, effort {g('effort')} N^2 m^2 s) has an "
                   f"envelope margin of {g('envelope_margin_min_nm')} N m between the collocation points "
                   f"({g('envelope_margin_min_nm_points')} N m at them), clearance {g('clearance_min_m')} m")
        raise NoFeasibleSwing(
            f"no motor-feasible swing of hand {hand} across the gap of {spacing:.5f} m, "
            f"{height:+.4f} m (rear bar {spacing_rear:.5f} m behind, {height_rear:+.4f} m"
            f"{_tilts(tilt_start, tilt_end)}): {why} ({fig.get('status')}, {fig.get('method', 'auto')})")
    plan = SwingPlan(hand=hand, spacing_m=float(spacing), height_m=float(height),
                     trajectory=res.trajectory, view_robot=view, T=float(res.T),
                     effort_n2m2s=float(res.effort_n2m2s), feasible=True, plan_time_s=wall,
                     plan_cpu_time_s=cpu, tilt_start_rad=tilt_start, tilt_end_rad=tilt_end)
    _PLANS[key] = plan
    return plan


def remember_plan(hand: int, result, robot: RobotParams = PAPER_ROBOT, motor: MotorParams = PAPER_MOTOR,
                  plan_time_s: float | None = None) -> SwingPlan:
    """Put an already solved regular-gap swing (a ``CollocationResult`` of
    ``solve(T="auto", robot=robot, motor=motor, hand=hand)``) into the plan cache, so that
    :func:`plan_swing` does not solve it again."""
    hand = _check_hand(hand)
    view = view_robot(hand, robot)
    if result.trajectory.robot != view:
        raise ParameterError(f"the swing was planned for another robot than hand {hand}'s view")
    if not result.feasible:
        raise NoFeasibleSwing(f"the given hand-{hand} swing is not motor-feasible ({result.status})")
    x0 = bar_spacing(robot)
    key = _plan_key(hand, x0, 0.0, x0, 0.0, robot, motor, 0.0, 0.0)
    _PLANS[key] = SwingPlan(hand=hand, spacing_m=x0, height_m=0.0, trajectory=result.trajectory,
                            view_robot=view, T=float(result.T), effort_n2m2s=float(result.effort_n2m2s),
                            feasible=True, plan_time_s=float(result.wall_time_s if plan_time_s is None
                                                             else plan_time_s))
    return _PLANS[key]


def _plan_key(hand, spacing, height, spacing_rear, height_rear, robot, motor, tilt_start, tilt_end) -> tuple:
    return (hand, round(float(spacing), 9), round(float(height), 9), round(float(spacing_rear), 9),
            round(float(height_rear), 9), robot, motor, round(tilt_start, 9), round(tilt_end, 9))


def _tilts(tilt_start: float, tilt_end: float) -> str:
    """The message's note of a swing's body tilts (none when both are zero)."""
    if tilt_start == 0.0 and tilt_end == 0.0:
        return ""
    return f", the body tilted {tilt_start:+.2f} rad at the start, {tilt_end:+.2f} rad at the end"


#: Body tilts (rad, :mod:`brachiation_mj.planning.gaps`) :func:`plan_ladder_swing` tries, in
#: order, at the start of a swing that has no motor-feasible swing from the hanging posture: the
#: body turned back toward the rear bar first (a long front gap after a short rear one).
TILTS: tuple[float, ...] = (-0.2, -0.4, 0.2, 0.4)


def plan_ladder_swing(hand: int, bars_xz, to_bar: int, robot: RobotParams = PAPER_ROBOT,
                      motor: MotorParams = PAPER_MOTOR) -> SwingPlan:
    """The swing of ``hand`` to bar ``to_bar`` of a ladder (``bars_xz``, the bars' (x, z)), the
    one place the gait and the ladder tasks' reference policy plan a swing: :func:`plan_swing`
    from the hanging posture; where that has no motor-feasible swing (a long front gap after a
    short rear one), from the body turned by the first of :data:`TILTS` that gives one (the
    dwell before it turns the body there: :class:`~brachiation_mj.control.hold.BodyTurn`). The
    first swing (to bar 2) starts where the episode starts, hanging. Raises
    :class:`NoFeasibleSwing` naming the gap and the tilts tried."""
    spacing, height, spacing_rear, height_rear = swing_bars(bars_xz, to_bar)
    kw = dict(spacing_rear=spacing_rear, height_rear=height_rear, robot=robot, motor=motor)
    try:
        return plan_swing(hand, spacing, height, **kw)
    except NoFeasibleSwing as exc:
        if to_bar < 3:
            raise
        for tilt in TILTS:
            try:
                return plan_swing(hand, spacing, height, tilt_start=tilt, **kw)
            except NoFeasibleSwing:
                continue
        raise NoFeasibleSwing(f"{exc}; nor with the body tilted by any of "
                              f"{', '.join(f'{t:+.1f}' for t in TILTS)} rad at the start") from exc


def _cached(plan: SwingPlan) -> SwingPlan:
    from dataclasses import replace

    return replace(plan, plan_time_s=0.0, plan_cpu_time_s=0.0)


def clear_plan_cache() -> None:
    """Forget every cached plan (and its trackers)."""
    _PLANS.clear()
    _TRACKERS.clear()


def known_plans() -> dict[tuple, SwingPlan]:
    """This process's plan cache (a copy), e.g. to hand the regular plans to worker processes."""
    return dict(_PLANS)


def adopt_plans(plans: dict[tuple, SwingPlan]) -> None:
    """Add plans of :func:`known_plans` (from another process) to this process's cache."""
    for key, plan in plans.items():
        _PLANS.setdefault(key, plan)


def make_controller(kind: str, trajectory: Trajectory, motor: MotorParams, robot: RobotParams):
    """A controller with ``torque(t, q, qd) -> (U2, U3)`` (N m) in the trajectory's view:
    ``"pd"`` the feed-forward + PD (gains for ``robot``), ``"tvlqr"`` the TVLQR of
    ``control/tvlqr.py`` (linearized on the trajectory's own robot: the mirrored one for hand 1)."""
    kind = check_choice("controller", kind, CONTROLLERS)
    if kind == "pd":
        kp, kd = default_gains(robot)
        return TrackingController(trajectory, motor, kp, kd)
    from brachiation_mj.control import choice, tvlqr

    return choice.make("tvlqr", trajectory, motor,  # its linearization kept per plan
                       hand_target_offset_m=tvlqr.seat_offset(trajectory, tvlqr.SEAT_DEPTH))


class _LeanTVLQR:
    """:meth:`TVLQRController.torque <brachiation_mj.control.tvlqr.TVLQRController.torque>` in
    Python floats for the per-step path: the plan's samples, torques and gains as tuples made
    once per plan, the same interpolation, gain step, feedback and envelope clip (equal to the
    controller's bit for bit: tests/test_ladder_scenario.py), no arrays made per step."""

    def __init__(self, controller) -> None:
        self._t = controller._t.tolist()
        self._x = [tuple(r) for r in controller._x.tolist()]
        self._u = [tuple(r) for r in controller._u.tolist()]
        self._k = [tuple(r) for r in controller.K.reshape(controller.K.shape[0], 12).tolist()]
        self._ff = [tuple(r) for r in controller.ff.tolist()]
        self._n = len(self._t) - 1
        self._dt = controller._dt
        motor = controller.motor
        self._scale = motor.stall_torque * 1.0  # torque_limits' scale at margin 0
        self._w0 = motor.no_load_speed

    def torque(self, t: float, q1: float, q2: float, q3: float, w1: float, w2: float, w3: float
               ) -> tuple[float, float]:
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
    """Voltages (V, ctrl order U2's, U3's) that track ``plan`` for either hand (module docstring)."""

    def __init__(self, plan: SwingPlan, controller: str = DEFAULT_CONTROLLER, motor: MotorParams = PAPER_MOTOR):
        self.plan = plan
        self.motor = motor
        self.mirrored = plan.hand == 1
        self.controller = make_controller(controller, plan.trajectory, motor, plan.view_robot)
        from brachiation_mj.control.tvlqr import TVLQRController

        lean = _LeanTVLQR if isinstance(self.controller, TVLQRController) else None
        self._lean = lean(self.controller) if lean is not None else None
        kt = motor.torque_constant  # drive_voltage's constants: i = U / (gear eta Kt), v = R i + Kt gear w
        self._drive = (motor.gear_ratio * motor.gear_efficiency * kt, motor.stall_current, motor.resistance,
                       kt * motor.gear_ratio, motor.rated_voltage)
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

    def fast_voltage(self, t: float, q: list[float], qd: list[float]) -> tuple[float, float]:
        """:meth:`voltage` for Python-float (q, qd), the per-step path of :func:`run_gait`: the
        same view map (mirror_state's formulas, tests/test_gait.py compares) and current drive
        (drive_voltage's) in scalar arithmetic."""
        t1, t2, t3 = q
        w1, w2, w3 = qd
        two_pi, pi = 2.0 * math.pi, math.pi
        if self.mirrored:
            phi2, phi3 = t1 + t2 + t3, t1 + t3
            n1 = phi2 - pi
            vq = ((n1 + pi) % two_pi - pi, ((t1 + pi) - phi3 + pi) % two_pi - pi,
                  ((phi3 - n1) + pi) % two_pi - pi)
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


def tracker_for(plan: SwingPlan, controller: str = DEFAULT_CONTROLLER, motor: MotorParams = PAPER_MOTOR
                ) -> SwingTracker:
    """The :class:`SwingTracker` of ``plan``, made once per plan and process (the trackers keep
    no state; TVLQR's Riccati recursion is 60 ms a plan, a traversal has 20 swings)."""
    key = (id(plan.trajectory), plan.hand, controller, motor)
    hit = _TRACKERS.get(key)
    if hit is None or hit[0] is not plan.trajectory:
        tracker = SwingTracker(plan, controller, motor)
        _TRACKERS[key] = (plan.trajectory, tracker)
        return tracker
    return hit[1]


@dataclass(frozen=True)
class GaitResult:
    """A traversal run by the gait: its outcome, the plans and the figures of the report."""

    bars: int
    outcome: tv.TraversalOutcome
    plans: tuple[SwingPlan, ...]  # one per started swing
    controller: str
    seed: int
    wall_time_s: float
    sim_time_s: float
    cpu_time_s: float  # this process's CPU time for the run (planner included)
    robot_mass_kg: float
    g: float
    scenario: sc.Scenario | None = None  # None: the gait's own start noise, the true state
    draw: sc.Draw | None = None  # the episode's model factors (with a scenario)

    @property
    def swings_completed(self) -> int:
        return self.outcome.bars_reached

    @property
    def reached_end(self) -> bool:
        return self.outcome.reached_end

    @property
    def cost_of_transport(self) -> float | None:
        """E / (m g d): electrical energy of the whole run over the distance gained (None if
        no swing was completed)."""
        if self.outcome.distance_m <= 0.0:
            return None
        return cost_of_transport(self.outcome.electrical_energy_j, self.robot_mass_kg,
                                 self.outcome.distance_m, self.g)

    @property
    def mechanical_cost_of_transport(self) -> float | None:
        """Positive mechanical work over m g d."""
        if self.outcome.distance_m <= 0.0:
            return None
        return cost_of_transport(self.outcome.positive_work_j, self.robot_mass_kg,
                                 self.outcome.distance_m, self.g)

    @property
    def plan_time_s(self) -> float:
        """Wall time (s) spent in the planner (0 when every plan was cached)."""
        return float(sum(p.plan_time_s for p in self.plans))

    @property
    def sim_wall_time_s(self) -> float:
        """Wall time (s) of the run without the planner's."""
        return max(self.wall_time_s - self.plan_time_s, 0.0)

    @property
    def real_time_factor_cpu(self) -> float:
        """Simulated over CPU time, the planner's excluded: the speed on an idle core."""
        cpu = self.cpu_time_s - sum(p.plan_cpu_time_s for p in self.plans)
        return self.sim_time_s / cpu if cpu > 0 else math.inf

    @property
    def real_time_factor(self) -> float:
        """Simulated over wall time, the planner's excluded (plans are cached)."""
        return self.sim_time_s / self.sim_wall_time_s if self.sim_wall_time_s > 0 else math.inf

    def to_dict(self) -> dict:
        swings = []
        for rec, plan in zip(self.outcome.swings, self.plans):
            swings.append({
                "hand": rec.hand, "from_bar": rec.from_bar, "to_bar": rec.to_bar,
                "spacing_m": rec.spacing_m, "height_m": rec.height_m, "tilt_start_rad": plan.tilt_start_rad,
                "T": plan.T,
                "effort": plan.effort_n2m2s, "plan_time_s": plan.plan_time_s,
                "grasp_time_s": rec.grasp_time_s, "impact_speed_mps": rec.impact_speed_mps,
                "energy_j": rec.energy_j, "positive_work_j": rec.positive_work_j,
                "tip_distance_m": rec.tip_distance_m, "status": rec.status,
            })
        plan_times = [p.plan_time_s for p in self.plans]
        return {
            "bars": self.bars,
            "swings_completed": self.swings_completed,
            "reached_end": self.reached_end,
            "status": self.outcome.status,
            "message": self.outcome.message,
            "swings": swings,
            "electrical_energy_j": self.outcome.electrical_energy_j,
            "positive_work_j": self.outcome.positive_work_j,
            "distance_m": self.outcome.distance_m,
            "cost_of_transport": self.cost_of_transport,
            "mechanical_cost_of_transport": self.mechanical_cost_of_transport,
            "plan_time_max_s": max(plan_times) if plan_times else 0.0,
            "sim_time_s": self.sim_time_s,
            "wall_time_s": self.wall_time_s,
            "plan_time_total_s": self.plan_time_s,
            "sim_wall_time_s": self.sim_wall_time_s,
            "real_time_factor": self.real_time_factor,
            "cpu_time_s": self.cpu_time_s,
            "real_time_factor_cpu": self.real_time_factor_cpu,
            "controller": self.controller,
            "seed": self.seed,
            **({} if self.scenario is None else {"scenario_levels": scenario_levels(self.scenario),
                                                 "draw": draw_dict(self.draw)}),
        }


def scenario_levels(s: sc.Scenario) -> dict:
    """A scenario's levels, with units in the names (as ``brachiation-mj robustness`` reports them)."""
    return {"mass": s.mass, "motor": s.motor, "friction_nms": s.friction, "start_angle_deg": s.start[0],
            "start_velocity_degps": s.start[1], "encoder_counts": s.encoder, "delay_s": s.delay}


def draw_dict(d: sc.Draw | None) -> dict | None:
    """An episode's draw as JSON: per body (mass, COM distance, inertia) and per motor
    (resistance, torque constant) factors, the hook friction (N m s; None: the model's own)."""
    if d is None:
        return None
    return {"bodies": list(sc.BODIES), "body_factor_columns": ["mass", "com", "inertia"],
            "body_factors": d.body_factors.tolist(), "motors": list(ACTUATORS),
            "motor_factor_columns": ["resistance", "torque_constant"],
            "motor_factors": d.motor_factors.tolist(), "mu1_nms": d.mu1}


#: Called after every physics step: (model, data, traversal). For videos and viewers.
FrameCallback = Callable[[mujoco.MjModel, mujoco.MjData, tv.Traversal], None]

_MODELS: dict[tuple, mujoco.MjModel] = {}


def _model(ladder: Ladder, robot: RobotParams, motor: MotorParams) -> mujoco.MjModel:
    """A fresh copy of the compiled ladder model (compiled once per ladder): a run writes the
    model (open hands' contact bits, the hook friction), and a hand reads its closed state
    from the model it is made on."""
    key = (ladder, robot, motor)
    if key not in _MODELS:
        _MODELS[key] = tv.ladder_model(ladder, robot, motor)
    return copy.deepcopy(_MODELS[key])


def start_posture(ladder: Ladder, robot: RobotParams = PAPER_ROBOT) -> np.ndarray:
    """Hand 1 on bar 1, hand 2 on bar 0, the body hanging: the paper's initial posture on the
    regular ladder, :func:`~brachiation_mj.robot.postures.hanging_posture` on others."""
    from brachiation_mj.mjcf.ladder import bar_positions

    pos = bar_positions(ladder, robot)
    rear = pos[0] - pos[1]
    if abs(rear[0] + bar_spacing(robot)) < _REGULAR_TOL and rear[1] == 0.0:
        return np.array(INITIAL_POSTURE)
    return hanging_posture(float(rear[0]), float(rear[1]), robot)


def swing_bars(bars_xz, to_bar: int) -> tuple[float, float, float, float]:
    """(spacing, height, spacing_rear, height_rear) in m of the swing to bar ``to_bar``, as
    :func:`plan_swing` takes them: about the holding bar ``to_bar - 1``, the target bar
    ``spacing`` ahead and ``height`` above, the rear bar ``to_bar - 2`` ``spacing_rear`` behind
    and ``height_rear`` above (``bars_xz``: the bars' (x, z), e.g. ``Traversal.bars_xz``)."""
    rear, hold, target = (np.asarray(bars_xz[i], dtype=float) for i in (to_bar - 2, to_bar - 1, to_bar))
    return (float(target[0] - hold[0]), float(target[1] - hold[1]),
            float(hold[0] - rear[0]), float(rear[1] - hold[1]))


def run_gait(
    bars: int = tv.LADDER_BARS,
    *,
    ladder: Ladder | None = None,
    irregular: bool = False,
    seed: int = 0,
    controller: str = DEFAULT_CONTROLLER,
    dwell_s: float = tv.DWELL_TIME,
    swing_time_limit_s: float = tv.SWING_TIME_LIMIT,
    angle_noise: float = ANGLE_NOISE,
    velocity_noise: float = VELOCITY_NOISE,
    capture_radius: float = CAPTURE_RADIUS,
    max_grasp_speed: float = MAX_GRASP_SPEED,
    robot: RobotParams = PAPER_ROBOT,
    motor: MotorParams = PAPER_MOTOR,
    scenario: sc.Scenario | None = None,
    progress: Progress | None = None,
    frame_callback: FrameCallback | None = None,
) -> GaitResult:
    """Brachiate ``bars`` regular bars (``irregular``: a ladder drawn from ``seed`` as the
    ladder_irregular task draws it; or ``ladder``, a :class:`Ladder` with pivot 1) from the
    seeded start (``seed``: the swing task's start noise, drawn after the ladder) to the last
    bar; see the module docstring. Stops at the first failure, at (bars - 2) * ``swing_time_limit_s`` of simulated
    time, or before a gap the planner has no feasible swing for (status ``no_feasible_swing``,
    the message names the gap, the swings so far kept). ``progress(done, total, what)`` before
    the first swing is planned (done 0) and after each swing; ``frame_callback(model, data,
    traversal)`` after every physics step.

    ``scenario`` (a :class:`~brachiation_mj.sim.scenario.Scenario`): the real robot differs
    from the one planned for. Its start level replaces ``angle_noise``/``velocity_noise``; its
    model factors, ``scenario.draw(seed)`` (a stream of its own: the ladder and the start are
    drawn as without it), are applied to the run's model (:func:`~brachiation_mj.sim.scenario.apply`)
    before the hands are made (the hook friction is each hand's at its grasp) and restored
    exactly at the end; the controller gets encoder readings of the hinges (its ``encoder``
    counts per revolution) with velocities estimated in the plan's view
    (:meth:`SwingTracker.sensed_voltage`; the estimate restarts at each swing: the plan it is
    relative to changes), and its voltages reach the motors ``delay`` s later
    (:class:`~brachiation_mj.sim.sensing.DelayLine`, at every physics step). Plans, gains and
    the current drive are the nominal robot's."""
    wall0, cpu0 = time.perf_counter(), time.process_time()
    seed = check_seed("seed", seed)
    rng = np.random.RandomState(seed)
    if not isinstance(irregular, bool):
        raise ParameterError(f"irregular must be a bool, got {irregular!r}")
    if ladder is None:
        ladder = tv.ladder_geometry(bars)
        if irregular:
            ladder = tv.irregular_ladder(rng, ladder.n_bars, robot=robot)
    elif not isinstance(ladder, Ladder) or ladder.pivot != 1 or ladder.n_bars < 3:
        raise ParameterError(f"ladder must be a Ladder of >= 3 bars with pivot 1, got {ladder!r}")
    n = ladder.n_bars
    controller = check_choice("controller", controller, CONTROLLERS)
    dwell_s = check_nonnegative("dwell_s", dwell_s)
    swing_time_limit_s = check_positive("swing_time_limit_s", swing_time_limit_s)
    angle_noise = check_nonnegative("angle_noise", angle_noise)
    velocity_noise = check_nonnegative("velocity_noise", velocity_noise)
    if scenario is not None and not isinstance(scenario, sc.Scenario):
        raise ParameterError(f"scenario must be a Scenario or None, got {scenario!r}")
    if ladder.names is not None:
        raise ParameterError("the gait's ladder must use the default bar names (bar_00 ...)")
    model = _model(ladder, robot, motor)
    draw, saved = None, None
    if scenario is not None:
        angle_noise, velocity_noise = scenario.angle_noise_rad, scenario.velocity_noise_radps
        draw = scenario.draw(seed)
        saved = sc.apply(model, draw)
    try:
        return _run(n, ladder, model, rng, seed, controller, dwell_s, swing_time_limit_s, angle_noise,
                    velocity_noise, capture_radius, max_grasp_speed, robot, motor, scenario, draw,
                    progress, frame_callback, wall0, cpu0)
    finally:
        if saved is not None:
            sc.restore(model, saved)


def _run(n, ladder, model, rng, seed, controller, dwell_s, swing_time_limit_s, angle_noise, velocity_noise,
         capture_radius, max_grasp_speed, robot, motor, scenario, draw, progress, frame_callback, wall0, cpu0
         ) -> GaitResult:
    data = mujoco.MjData(model)
    trav = tv.Traversal(model, data, n, dwell_s, capture_radius, max_grasp_speed, robot)
    tv.start_state(model, data, start_posture(ladder, robot), rng, angle_noise, velocity_noise)
    trav.start()
    hinges = list(free.HINGE_DOFS)
    act = [model.actuator(a).id for a in ACTUATORS]
    time_limit = (n - 2) * swing_time_limit_s
    plans: list[SwingPlan] = []
    total = n - 2

    def result() -> GaitResult:
        return _result(n, trav, plans, controller, seed, wall0, cpu0, data, robot, scenario, draw)

    def plan_for(hand: int, to_bar: int) -> SwingPlan:
        return plan_ladder_swing(hand, trav.bars_xz, to_bar, robot, motor)

    report(progress, 0, total, "planning the first swing")  # seconds a gap with a cold plan cache
    try:
        plan = plan_for(tv.START_SWING.index, 2)
    except NoFeasibleSwing as exc:
        trav.stop(tv.NO_FEASIBLE_SWING, f"before gap 1 -> 2 (swing 0): {exc}")
        return result()
    plans.append(plan)
    tracker = tracker_for(plan, controller, motor)
    next_tracker: SwingTracker | None = None
    swing_t0 = 0.0
    dt = model.opt.timestep
    qpos, qvel, ctrl = data.qpos, data.qvel, data.ctrl
    i1, i2, i3 = (int(i) for i in to_paper(np.array(hinges)))  # theta1, theta2, theta3
    a2, a3 = act
    counts = scenario.encoder if scenario is not None else 0
    delay_line = DelayLine(scenario.delay, dt) if scenario is not None and scenario.delay else None

    def new_encoder() -> Encoder | None:
        return Encoder(counts, dt, VELOCITY_FILTER_TAU, planned=tracker.controller.planned) if counts else None

    encoder = new_encoder()
    turn: BodyTurn | None = None  # the dwell's turn of the body into a tilted swing's start
    turn_t0 = 0.0
    step, step1, after_step = mujoco.mj_step, mujoco.mj_step1, trav.after_step
    while trav.phase != tv.DONE:
        if trav.phase == tv.DWELL:  # both hands hold: the closed chain's hold, not the plan
            if encoder is not None:
                vq, vqd = encoder.estimate(data.time - swing_t0, tracker.view_angles(
                    encoder.read((qpos[i1], qpos[i2], qpos[i3]))))
            else:
                vq, vqd = tracker.view_state((qpos[i1], qpos[i2], qpos[i3]), (qvel[i1], qvel[i2], qvel[i3]))
            volts = (tracker.hold_voltage(vq, vqd) if turn is None
                     else tracker.turn_voltage(turn, data.time - turn_t0, vq, vqd))
        elif encoder is not None:
            volts = tracker.sensed_voltage(data.time - swing_t0, encoder.read((qpos[i1], qpos[i2], qpos[i3])),
                                           encoder)
        else:
            qp, qv = qpos.tolist(), qvel.tolist()
            volts = tracker.fast_voltage(data.time - swing_t0, (qp[i1], qp[i2], qp[i3]), (qv[i1], qv[i2], qv[i3]))
        if delay_line is not None:
            volts = delay_line(volts)
        ctrl[a2], ctrl[a3] = volts
        step(model, data)
        # positions, velocities and contacts at the new state, as dm_control's Physics.step
        # leaves them (mj_step1): the rules see what the ladder task sees
        step1(model, data)
        events = after_step()
        if frame_callback is not None:
            frame_callback(model, data, trav)
        if "grasp" in events:
            report(progress, trav.bars_reached, total, f"swing {trav.bars_reached} of {total}")
            nxt = trav.next_swing()
            if nxt is not None and trav.phase != tv.DONE:
                try:
                    plans.append(plan_for(nxt[0], nxt[2]))
                except NoFeasibleSwing as exc:
                    trav.stop(tv.NO_FEASIBLE_SWING, f"before gap {nxt[2] - 1} -> {nxt[2]} "
                                                    f"(swing {len(plans)}): {exc}")
                    break
                next_tracker = tracker_for(plans[-1], controller, motor)
                if plans[-1].tilt_start_rad != 0.0:  # turn the body into its start in a longer dwell
                    q_now = (qpos[i1], qpos[i2], qpos[i3])
                    q = (tracker.view_angles(encoder.read(q_now)) if encoder is not None
                         else tracker.view_state(q_now, (0.0, 0.0, 0.0))[0])
                    turn, turn_t0 = next_tracker.turn_from(float(q[0] + q[2])), data.time
                    trav.extend_dwell(turn.duration)
        if "swing" in events:
            tracker, next_tracker, turn = next_tracker, None, None
            swing_t0 = data.time
            encoder = new_encoder()
        if trav.phase != tv.DONE and data.time >= time_limit - 0.5 * dt:
            trav.stop(tv.TIME_LIMIT, f"bar {n - 1} not reached within {time_limit:g} s")
    return result()


def _result(n, trav, plans, controller, seed, wall0, cpu0, data, robot, scenario=None, draw=None) -> GaitResult:
    out = trav.outcome()
    started = len(out.swings)
    return GaitResult(bars=n, outcome=out, plans=tuple(plans[:started]), controller=controller,
                      seed=seed, wall_time_s=time.perf_counter() - wall0, sim_time_s=float(data.time),
                      cpu_time_s=time.process_time() - cpu0,
                      robot_mass_kg=robot.m0 + robot.m1 + robot.m2 + robot.m3, g=robot.g,
                      scenario=scenario, draw=draw)


@dataclass(frozen=True)
class GaitEvaluation:
    """``episodes`` seeded traversals (seeds ``seed`` .. ``seed + episodes - 1``)."""

    results: tuple[GaitResult, ...]
    seed: int

    @property
    def episodes(self) -> int:
        return len(self.results)

    @property
    def success_rate(self) -> float:
        return sum(r.reached_end for r in self.results) / len(self.results)

    def failures(self) -> dict[str, int]:
        """Failed episodes by status."""
        out: dict[str, int] = {}
        for r in self.results:
            if not r.reached_end:
                out[r.outcome.status] = out.get(r.outcome.status, 0) + 1
        return out

    def to_dict(self) -> dict:
        first = self.results[0].to_dict()
        cots = [r.cost_of_transport for r in self.results if r.reached_end]
        return {
            **first,
            "episodes": self.episodes,
            "seed": self.seed,
            "success_rate": self.success_rate,
            "failures": self.failures(),
            "seeds": [self.seed, self.seed + self.episodes - 1],
            "failed_episodes": [failure_dict(k, r) for k, r in enumerate(self.results) if not r.reached_end],
            "cost_of_transport_mean": float(np.mean(cots)) if cots else None,
            "impact_speed_max_mps": max((s.impact_speed_mps for r in self.results for s in r.outcome.swings
                                         if s.impact_speed_mps is not None), default=None),
            "tip_distance_max_m": max((s.tip_distance_m for r in self.results for s in r.outcome.swings
                                       if s.tip_distance_m is not None), default=None),
            "real_time_factor_min": min(r.real_time_factor for r in self.results),
            "real_time_factor_cpu_min": min(r.real_time_factor_cpu for r in self.results),
            "wall_time_s_total": sum(r.wall_time_s for r in self.results),
        }


def failure_dict(index: int, r: GaitResult) -> dict:
    """A failed episode for the JSON: its index and seed, status and message, the swing it
    failed in (hand, bars, gap) and, with a scenario, its draw."""
    failed = next((s for s in r.outcome.swings if s.status != "grasped"), None)
    out = {"index": index, "seed": r.seed, "status": r.outcome.status, "message": r.outcome.message,
           "swings_completed": r.swings_completed,
           "failed_swing": None if failed is None else {
               "index": failed.index, "hand": failed.hand, "from_bar": failed.from_bar, "to_bar": failed.to_bar,
               "spacing_m": failed.spacing_m, "height_m": failed.height_m,
               "rejected_touches": failed.rejected_touches}}
    if r.draw is not None:
        out["draw"] = draw_dict(r.draw)
    return out


def evaluate_gait(episodes: int = 100, seed: int = 0, progress: Progress | None = None,
                  **kwargs) -> GaitEvaluation:
    """:func:`run_gait` at seeds ``seed`` .. ``seed + episodes - 1`` (``kwargs`` as there);
    the first episode's traversal is the report's (``to_dict``)."""
    from brachiation_mj._checks import check_int

    episodes = check_int("episodes", episodes, low=1)
    seed = check_seed("seed", seed)
    results = []
    for k in range(episodes):
        results.append(run_gait(seed=seed + k, **kwargs))
        report(progress, k + 1, episodes, f"episode {k + 1} of {episodes}")
    return GaitEvaluation(tuple(results), seed)


__all__ = [
    "TILTS", "GaitEvaluation", "adopt_plans", "draw_dict", "evaluate_gait", "failure_dict", "known_plans",
    "plan_ladder_swing", "remember_plan",
    "scenario_levels", "tracker_for",
    "ACROMONK_COST_OF_TRANSPORT", "CONTROLLERS", "GaitResult", "NoFeasibleSwing", "RICMONK_COST_OF_TRANSPORT",
    "SwingPlan", "SwingTracker", "clear_plan_cache", "make_controller", "plan_swing", "run_gait",
    "start_posture", "swing_bars", "view_robot",
]
