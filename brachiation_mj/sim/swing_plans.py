"""The swings of a ladder traversal: planned for either hand in the holding hand's view, cached.

:func:`plan_swing` is the one place that asks the planner for the swing of a hand across a
gap, in the view of the *holding* hand: a hand-2 swing is the paper's problem (link 1 holds,
``PAPER_ROBOT``), a hand-1 swing the same problem for the mirrored robot
(``PAPER_ROBOT.mirrored()``: link 2 holds, other masses, COMs and inertias, so another T).
Plans are cached in the process, keyed by (hand, gap, body tilts, robot, motor)
(:func:`known_plans`, :func:`adopt_plans` hand them to worker processes), and on disk by
:mod:`brachiation_mj.planning.plan_cache`. The gait and the ladder tasks' reference policy ask
through :func:`plan_ladder_swing`: from the hanging posture, or where that has no motor-feasible
swing, from the body turned by one of :data:`TILTS`; the dwell before such a swing is
:data:`~brachiation_mj.control.hold.TURN_TIME` longer and turns the body into its start
(:class:`~brachiation_mj.control.hold.BodyTurn`).

Spacings and heights in m, tilts in rad, times in s.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from brachiation_mj.checks import check_positive
from brachiation_mj.errors import BrachiationError, ParameterError
from brachiation_mj.mjcf.ladder_model import REGULAR_TOL
from brachiation_mj.planning.gaps import TILT_LIMIT, check_hand
from brachiation_mj.planning.trajectory import Trajectory
from brachiation_mj.robot.params import PAPER_MOTOR, PAPER_ROBOT, MotorParams, RobotParams, bar_spacing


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


def plan_swing(
    hand: int,
    spacing: float | None = None,
    height: float = 0.0,
    *,
    spacing_rear: float | None = None,
    height_rear: float = 0.0,
    tilt: tuple[float, float] = (0.0, 0.0),
    robot: RobotParams = PAPER_ROBOT,
    motor: MotorParams = PAPER_MOTOR,
) -> SwingPlan:
    """The least-effort motor-feasible swing of ``hand`` from the bar ``spacing_rear`` behind
    (``height_rear`` above) the holding bar to the bar ``spacing`` ahead (``height`` above), in
    the holding hand's view; spacings default to the regular X = 2 l1 sin 25 deg (m).
    ``tilt`` (rad): the body turned from the vertical at the (start, end)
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

    hand = check_hand(hand)
    x0 = bar_spacing(robot)
    spacing = x0 if spacing is None else spacing
    spacing_rear = x0 if spacing_rear is None else spacing_rear
    for name, value in (("spacing", spacing), ("spacing_rear", spacing_rear)):
        check_positive(name, value)
    for name, value in (("height", height), ("height_rear", height_rear)):
        if not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ParameterError(f"{name} must be a finite number (m), got {value!r}")
    try:
        tilt_start, tilt_end = tilt
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"tilt must be a (start, end) pair of angles (rad), got {tilt!r}") from exc
    for name, value in (("tilt (start)", tilt_start), ("tilt (end)", tilt_end)):
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or not math.isfinite(value)
            or abs(value) > TILT_LIMIT
        ):
            raise ParameterError(f"{name} must be a finite number within +-{TILT_LIMIT} rad, got {value!r}")
    tilt_start, tilt_end = float(tilt_start) + 0.0, float(tilt_end) + 0.0
    key = _plan_key(hand, (spacing, height, spacing_rear, height_rear), (tilt_start, tilt_end), robot, motor)
    if key in _PLANS:
        return _cached(_PLANS[key])
    view = view_robot(hand, robot)
    regular = (
        abs(spacing - x0) <= REGULAR_TOL
        and abs(spacing_rear - x0) <= REGULAR_TOL
        and height == 0.0
        and height_rear == 0.0
        and tilt_start == 0.0
        and tilt_end == 0.0
    )
    if not regular:  # the regular gap's swing first: the start of this one
        base = plan_swing(hand, robot=robot, motor=motor)
        base_key = plan_cache.key_for("auto", robot=robot, motor=motor, hand=hand, spacing=(x0, x0), height=(0.0, 0.0))
    start, cpu_start = time.perf_counter(), time.process_time()
    try:
        if regular:
            res = plan_cache.plan("auto", robot=robot, motor=motor, hand=hand, spacing=(x0, x0), height=(0.0, 0.0))
        else:  # from the regular gap's swing (two solves), solve("auto") only where that fails
            res = plan_cache.plan_near(
                base.trajectory,
                base_key,
                robot=robot,
                motor=motor,
                hand=hand,
                spacing=(float(spacing_rear), float(spacing)),
                height=(float(height_rear), float(height)),
                tilt=(tilt_start, tilt_end),
            )
    except ParameterError as exc:  # no hanging posture reaches this gap
        raise NoFeasibleSwing(
            f"no swing of hand {hand} across the gap of {spacing:.5f} m, {height:+.4f} m "
            f"(rear bar {spacing_rear:.5f} m behind, {height_rear:+.4f} m{_tilts(tilt_start, tilt_end)}): "
            f"{exc}"
        ) from exc
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu_start
    if not res.feasible:
        fig = res.figures
        if fig.get("least_violation_nm") is not None:
            why = f"the least envelope violation is {fig['least_violation_nm']:.4g} N m"
        else:  # a converged swing that fails the checks between the collocation points

            def g(key: str) -> str:
                v = fig.get(key)
                return f"{v:.4g}" if isinstance(v, (int, float)) else str(v)

            why = (
                f"the best swing found (T {float(res.T):.3f} s, effort {g('effort')} N^2 m^2 s) has an "
                f"envelope margin of {g('envelope_margin_min_nm')} N m between the collocation points "
                f"({g('envelope_margin_min_nm_points')} N m at them), clearance {g('clearance_min_m')} m"
            )
        raise NoFeasibleSwing(
            f"no motor-feasible swing of hand {hand} across the gap of {spacing:.5f} m, "
            f"{height:+.4f} m (rear bar {spacing_rear:.5f} m behind, {height_rear:+.4f} m"
            f"{_tilts(tilt_start, tilt_end)}): {why} ({fig.get('status')}, {fig.get('method', 'auto')})"
        )
    plan = SwingPlan(
        hand=hand,
        spacing_m=float(spacing),
        height_m=float(height),
        trajectory=res.trajectory,
        view_robot=view,
        T=float(res.T),
        effort_n2m2s=float(res.effort_n2m2s),
        feasible=True,
        plan_time_s=wall,
        plan_cpu_time_s=cpu,
        tilt_start_rad=tilt_start,
        tilt_end_rad=tilt_end,
    )
    _PLANS[key] = plan
    return plan


def remember_plan(
    hand: int,
    result,
    robot: RobotParams = PAPER_ROBOT,
    motor: MotorParams = PAPER_MOTOR,
    plan_time_s: float | None = None,
) -> SwingPlan:
    """Put an already solved regular-gap swing (a ``CollocationResult`` of
    ``solve(T="auto", robot=robot, motor=motor, hand=hand)``) into the plan cache, so that
    :func:`plan_swing` does not solve it again."""
    hand = check_hand(hand)
    view = view_robot(hand, robot)
    if result.trajectory.robot != view:
        raise ParameterError(f"the swing was planned for another robot than hand {hand}'s view")
    if not result.feasible:
        raise NoFeasibleSwing(f"the given hand-{hand} swing is not motor-feasible ({result.status})")
    x0 = bar_spacing(robot)
    key = _plan_key(hand, (x0, 0.0, x0, 0.0), (0.0, 0.0), robot, motor)
    _PLANS[key] = SwingPlan(
        hand=hand,
        spacing_m=x0,
        height_m=0.0,
        trajectory=result.trajectory,
        view_robot=view,
        T=float(result.T),
        effort_n2m2s=float(result.effort_n2m2s),
        feasible=True,
        plan_time_s=float(result.wall_time_s if plan_time_s is None else plan_time_s),
    )
    return _PLANS[key]


def _plan_key(
    hand: int, gap: tuple[float, float, float, float], tilt: tuple[float, float], robot: RobotParams, motor: MotorParams
) -> tuple:
    """The process cache's key: the hand, the gap (spacing, height, spacing_rear, height_rear)
    and the tilts (start, end) rounded to 1e-9, the robot and the motor."""
    spacing, height, spacing_rear, height_rear = gap
    return (
        hand,
        round(float(spacing), 9),
        round(float(height), 9),
        round(float(spacing_rear), 9),
        round(float(height_rear), 9),
        robot,
        motor,
        round(tilt[0], 9),
        round(tilt[1], 9),
    )


def _tilts(tilt_start: float, tilt_end: float) -> str:
    """The message's note of a swing's body tilts (none when both are zero)."""
    if tilt_start == 0.0 and tilt_end == 0.0:
        return ""
    return f", the body tilted {tilt_start:+.2f} rad at the start, {tilt_end:+.2f} rad at the end"


#: Body tilts (rad, :mod:`brachiation_mj.planning.gaps`) :func:`plan_ladder_swing` tries, in
#: order, at the start of a swing that has no motor-feasible swing from the hanging posture: the
#: body turned back toward the rear bar first (a long front gap after a short rear one).
TILTS: tuple[float, ...] = (-0.2, -0.4, 0.2, 0.4)


def plan_ladder_swing(
    hand: int, bars_xz, to_bar: int, robot: RobotParams = PAPER_ROBOT, motor: MotorParams = PAPER_MOTOR
) -> SwingPlan:
    """The swing of ``hand`` to bar ``to_bar`` of a ladder (``bars_xz``, the bars' (x, z)), the
    one place the gait and the ladder tasks' reference policy plan a swing: :func:`plan_swing`
    from the hanging posture; where that has no motor-feasible swing (a long front gap after a
    short rear one), from the body turned by the first of :data:`TILTS` that gives one (the
    dwell before it turns the body there: :class:`~brachiation_mj.control.hold.BodyTurn`). The
    first swing (to bar 2) starts where the episode starts, hanging. Raises
    :class:`NoFeasibleSwing` naming the gap and the tilts tried."""
    spacing, height, spacing_rear, height_rear = swing_bars(bars_xz, to_bar)
    kw: dict[str, Any] = dict(spacing_rear=spacing_rear, height_rear=height_rear, robot=robot, motor=motor)
    try:
        return plan_swing(hand, spacing, height, **kw)
    except NoFeasibleSwing as exc:
        if to_bar < 3:
            raise
        for tilt in TILTS:
            try:
                return plan_swing(hand, spacing, height, tilt=(tilt, 0.0), **kw)
            except NoFeasibleSwing:
                continue
        raise NoFeasibleSwing(
            f"{exc}; nor with the body tilted by any of {', '.join(f'{t:+.1f}' for t in TILTS)} rad at the start"
        ) from exc


def _cached(plan: SwingPlan) -> SwingPlan:
    return replace(plan, plan_time_s=0.0, plan_cpu_time_s=0.0)


def clear_plan_cache() -> None:
    """Forget every plan cached in this process (the on-disk cache stays)."""
    _PLANS.clear()


def known_plans() -> dict[tuple, SwingPlan]:
    """This process's plan cache (a copy), e.g. to hand the regular plans to worker processes."""
    return dict(_PLANS)


def adopt_plans(plans: dict[tuple, SwingPlan]) -> None:
    """Add plans of :func:`known_plans` (from another process) to this process's cache."""
    for key, plan in plans.items():
        _PLANS.setdefault(key, plan)


def swing_bars(bars_xz, to_bar: int) -> tuple[float, float, float, float]:
    """(spacing, height, spacing_rear, height_rear) in m of the swing to bar ``to_bar``, as
    :func:`plan_swing` takes them: about the holding bar ``to_bar - 1``, the target bar
    ``spacing`` ahead and ``height`` above, the rear bar ``to_bar - 2`` ``spacing_rear`` behind
    and ``height_rear`` above (``bars_xz``: the bars' (x, z), e.g. ``Traversal.bars_xz``)."""
    rear, hold, target = (np.asarray(bars_xz[i], dtype=float) for i in (to_bar - 2, to_bar - 1, to_bar))
    return (float(target[0] - hold[0]), float(target[1] - hold[1]), float(hold[0] - rear[0]), float(rear[1] - hold[1]))


__all__ = [
    "NoFeasibleSwing",
    "SwingPlan",
    "TILTS",
    "adopt_plans",
    "clear_plan_cache",
    "known_plans",
    "plan_ladder_swing",
    "plan_swing",
    "remember_plan",
    "swing_bars",
    "view_robot",
]
