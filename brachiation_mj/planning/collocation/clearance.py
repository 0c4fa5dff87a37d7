"""Clearance geometry: the robot's collision capsules against the bars (read from the MJCF).

The robot's collision capsules (arm1, torso, arm2 and hook 2's finger) keep, at every
collocation point, the distance from each bar's axis to their core segment (the exact closest
point, a C1 function of the angles) >= bar radius + capsule radius: touching allowed, passing
through not. Link 1 hangs from bar_pivot and is exempt from it (as in the MJCF). Hook 2's
finger starts touching bar_rear: the hand opens to let go, so the finger is exempt from
bar_rear during the first :data:`HOOK_WINDOW_FRACTION` of T (0.1 s of 0.7 s), at whose end
hook2_tip must be HAND2.release_distance_m (3 cm) from the bar's axis. It ends touching
bar_target with no exemption: the J hook's mouth faces the swing. Arm 2's own capsule is never
exempt. Bar positions are read through :func:`bar_positions` only.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from brachiation_mj.mjcf.hands import HAND2
from brachiation_mj.planning.gaps import SwingGap, capsules_for, swing_gap
from brachiation_mj.robot import dynamics, kinematics
from brachiation_mj.robot.params import BAR_RADIUS, PAPER_ROBOT, RobotParams

#: Fraction of T at the start during which hook 2's finger may touch bar_rear (0.1 s of
#: 0.7 s): the opened hand letting go. By then hook2_tip must be HAND2.release_distance_m from
#: the bar's axis (a constraint), where the hand closes again (as in MuJoCo and the task).
HOOK_WINDOW_FRACTION: float = 0.1 / 0.7


def resolve_gap(robot: RobotParams, gap: SwingGap | None) -> SwingGap:
    """``gap``, or hand 2 at the ladder's default gap of the robot ``robot`` plans with."""
    return swing_gap(2, None, 0.0, robot) if gap is None else gap


@lru_cache(maxsize=64)
def bar_xz(robot: RobotParams = PAPER_ROBOT, gap: SwingGap | None = None) -> dict[str, tuple[float, float]]:
    """{name: (x, z)} (m) of the swing's three bars about the holding bar (at the origin).

    ``robot`` is the robot the planner uses (link 1 holds: the mirrored robot for hand 1),
    ``gap`` the :class:`~brachiation_mj.planning.gaps.SwingGap` (None: hand 2, default gap).
    Read from the one source of bar positions, :func:`brachiation_mj.mjcf.ladder.bar_position_dict`,
    for the gap's ladder (:meth:`SwingGap.ladder`) of the physical robot.
    """
    from brachiation_mj.mjcf.ladder import bar_position_dict

    gap = resolve_gap(robot, gap)
    physical = gap.planning_robot(robot)  # mirroring is an involution
    return bar_position_dict(gap.ladder(physical), robot=physical)


def bar_positions(robot: RobotParams = PAPER_ROBOT, gap: SwingGap | None = None) -> tuple[dict[str, float], float]:
    """(x (m) of each bar's axis in the plane, by name; bar radius (m)) of the swing scene.

    The x of :func:`bar_xz` (hook 1's bar_pivot at x = 0)."""
    return {name: xz[0] for name, xz in bar_xz(robot, gap).items()}, BAR_RADIUS


@dataclass(frozen=True)
class Capsule:
    """A collision capsule of the robot, from ``s0`` to ``s1`` (m) along its link's axis.

    ``link`` 1 is measured from the hook, 2 (arm 2) and 3 (torso) from the shoulder. A hook
    finger is a capsule along the bar (y), a point in the plane: ``s0 == s1``. ``offset`` (m)
    is the capsule's distance from the link's axis along the link frame's x (the direction in
    which the link turns when its angle grows): hook 2's finger sits on the trailing side.
    """

    geom: str
    link: int
    s0: float
    s1: float
    radius: float
    bars: tuple[str, ...]  # bars this capsule is kept clear of
    offset: float = 0.0


@lru_cache(maxsize=64)
def clearance_geometry(
    robot: RobotParams = PAPER_ROBOT, gap: SwingGap | None = None
) -> tuple[dict[str, float], float, tuple[Capsule, ...]]:
    """(bar x positions, bar radius, robot capsules) read from the MJCF's collision geoms.

    The capsules are the free model's, in the planning robot's link frames
    (:func:`brachiation_mj.planning.gaps.capsules_for`: mirrored for hand 1). Pairs that cannot
    meet whatever the angles (by the triangle inequality from the hook or the shoulder, both at
    fixed distances from bar_pivot's axis) are left out, and link 1 is not checked against
    bar_pivot, from which it hangs (excluded in the MJCF too).
    """
    gap = resolve_gap(robot, gap)
    bar_x, bar_radius = bar_positions(robot, gap)
    dist = {name: float(np.hypot(*xz)) for name, xz in bar_xz(robot, gap).items()}
    caps: list[Capsule] = []
    for geom, link, s0, s1, radius, offset in capsules_for(gap, gap.planning_robot(robot)):
        bars = []
        for name in bar_x:
            if link == 1 and name == "bar_pivot":
                continue
            reach = bar_radius + radius + abs(offset)
            if link == 1:
                lo, hi = min(abs(s0), abs(s1)), max(abs(s0), abs(s1))
            else:  # s from the shoulder, which is l1 from bar_pivot's axis
                lo = max(0.0, robot.l1 - max(s0, s1)) if robot.l1 > min(s0, s1) else min(s0, s1) - robot.l1
                hi = robot.l1 + max(s0, s1)
            if lo - reach - 1e-3 <= dist[name] <= hi + reach + 1e-3:  # 1 mm allowance
                bars.append(name)
        if bars:
            caps.append(Capsule(geom, link, s0, s1, radius, tuple(bars), offset))
    return bar_x, bar_radius, tuple(caps)


def pair_set(robot: RobotParams = PAPER_ROBOT, gap: SwingGap | None = None) -> tuple[tuple[Capsule, str], ...]:
    """The (capsule, bar) pairs kept clear for this gap (:func:`clearance_geometry`'s, in order).

    Which pairs can meet depends on the gap only through the bars' distances from bar_pivot,
    so every practical ladder gap of a hand has the same set, and shares one built problem."""
    _, _, caps = clearance_geometry(robot, gap)
    return tuple((cap, bar) for cap in caps for bar in cap.bars)


def capsule_distance2(
    cap: Capsule,
    bar_xpos: float | ca.SX,
    t1,
    t2,
    t3,
    robot: RobotParams = PAPER_ROBOT,
    lib=ca,
    bar_zpos: float | ca.SX = 0.0,
):
    """Squared distance (m^2) from a bar's axis to the capsule's core segment.

    With b the bar from the link's joint, e the link's unit vector and n its normal in the
    plane (the link frame's x), the closest point of the segment (offset w along n) is at
    c = clamp(b.e, s0, s1) and d^2 = (b.e - c)^2 + (b.n - w)^2, which is C1 in the angles
    (the clamp's kinks are where d^2 has zero slope along the link).
    """
    fmin, fmax = (ca.fmin, ca.fmax) if lib is ca else (np.minimum, np.maximum)
    if cap.link == 1:
        px, pz, phi = 0.0, 0.0, t1
    else:
        px, pz = kinematics.shoulder_xz(t1, robot, sin=lib.sin, cos=lib.cos)
        phi = t1 + t3 if cap.link == 3 else t1 + t2 + t3
    bx, bz = bar_xpos - px, bar_zpos - pz
    along = bx * lib.sin(phi) - bz * lib.cos(phi)
    across = bx * lib.cos(phi) + bz * lib.sin(phi)
    c = fmin(fmax(along, cap.s0), cap.s1)
    return (along - c) ** 2 + (across - cap.offset) ** 2


def hook_exempt(cap: Capsule, bar: str, t, T: float, hand=HAND2):
    """True where the moving hand's finger may touch ``bar``: while the hand opens to let go of
    bar_rear at the start (the hand rule: :data:`brachiation_mj.mjcf.hands.HAND2`, or HAND1 for
    a swing of hand 1). It arrives on bar_target closed, through the hook's mouth."""
    t = np.asarray(t, dtype=float)
    if cap.geom not in hand.finger_geoms:
        return np.zeros(t.shape, dtype=bool)
    w = HOOK_WINDOW_FRACTION * T
    if bar == "bar_rear":
        return t < w - 1e-12
    return np.zeros(t.shape, dtype=bool)


def clearance(q, robot: RobotParams = PAPER_ROBOT, t=None, T: float | None = None, gap: SwingGap | None = None):
    """Least surface gap (m) between the robot's collision capsules and the bars, per sample.

    ``q`` (..., 3), the planning robot's angles (``robot``: mirrored for a swing of hand 1, as
    ``gap`` says). With ``t`` and ``T`` given, the moving hook's exemption windows are applied
    as in the optimizer. Negative means a capsule cuts into a bar.
    """
    q = dynamics.as_state("q", q)
    gap = resolve_gap(robot, gap)
    bar_x, bar_r, caps = clearance_geometry(robot, gap)
    bar_z = {name: xz[1] for name, xz in bar_xz(robot, gap).items()}
    hand = gap.hand_spec
    t1, t2, t3 = q[..., 0], q[..., 1], q[..., 2]
    least = np.full(q.shape[:-1], np.inf)
    for cap in caps:
        for bar in cap.bars:
            d2 = capsule_distance2(cap, bar_x[bar], t1, t2, t3, robot, np, bar_z[bar])
            d = np.sqrt(np.maximum(d2, 0.0)) - bar_r - cap.radius
            if t is not None and T is not None:
                d = np.where(hook_exempt(cap, bar, t, T, hand), np.inf, d)
            least = np.minimum(least, d)
    return least


__all__ = [
    "HOOK_WINDOW_FRACTION",
    "Capsule",
    "bar_positions",
    "bar_xz",
    "capsule_distance2",
    "clearance",
    "clearance_geometry",
    "hook_exempt",
    "pair_set",
    "resolve_gap",
]
