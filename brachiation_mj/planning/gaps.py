"""One swing's hand and gap: which hand moves, where its bars are, the postures and capsules.

A swing of hand 2 is the paper's swing: link 1 holds the pivot bar, link 2 leaves the bar
``spacing_rear_m`` behind (``height_rear_m`` above) and catches the bar ``spacing_front_m``
ahead (``height_front_m`` above). A swing of hand 1 is the same problem for the mirrored robot
(:meth:`RobotParams.mirrored`: link 2 holds, hand 1 moves), with the same bars: mirroring
relabels the links (:func:`~brachiation_mj.robot.params.mirror_state`), it does not reflect the
plane, so the direction of travel stays +x and the bars keep their (x, z).

Postures: :func:`brachiation_mj.robot.postures.gap_postures` of the planning robot (the
mirrored one for hand 1): both hooks on their bars' axes, the body hanging vertically, the
shoulder below the line of the two bars. At the paper's spacing X0 = 2 l1 sin 25 deg and equal
heights that is the paper's INITIAL/FINAL posture for either hand (the final posture of a
hand-2 swing, mirrored, is the initial posture of the next hand-1 swing), and the planner uses
those constants there, so the default problem is the paper's to the last bit.

Tilts: on an irregular ladder some swings of hand 2 across a long front gap after a short
rear one have no motor-feasible swing from the hanging posture. The body may then start turned
about the shoulder (the dwell before turns it there): ``tilt_start_rad`` and ``tilt_end_rad`` are the
body's absolute angle phi3 = theta1 + theta3 from the vertical at either end (rad, positive
toward +x, the direction of travel; a negative tilt turns the body back toward the rear bar).
Both hooks stay on their bars: the posture moves along n = (0, -1, 1) (theta3 by +tilt, theta2
by -tilt), which leaves theta1 and phi2 = theta1 + theta2 + theta3 unchanged. Mirroring keeps
phi3 (:func:`~brachiation_mj.robot.params.mirror_state`), so a tilt means the same turn of the
body in either hand's view. The closed chain turns and holds the body with the motors
(:class:`brachiation_mj.control.hold.BodyTurn`); :func:`brachiation_mj.sim.gait.plan_ladder_swing`
says when the gait tilts.

Capsules: the free model's (:mod:`brachiation_mj.mjcf.free`, where both hands are J hooks:
the pinned scene's geoms, hand 1's finger placed by ``free.HOOK_REACH`` and ``HOOK_ANGLE``)
collision geoms in the planning robot's link frames. For hand 1 a geom on old link 2 at
distance s from the shoulder and offset w becomes one on new link 1 at s' = l2 - s from the
holding hook and offset -w (the reversed link's axis and normal both flip), a geom on old
link 1 becomes one on new link 2 at s' = l1 - s, offset -w, the body's stay. Hand 1's J hook
(14 mm beyond the tip, 45 deg toward body +x) then lands exactly where hand 2's finger is in
the paper's swing: hand 1's hook is hand 2's hook seen from the bar.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from brachiation_mj.checks import check_number
from brachiation_mj.errors import ParameterError
from brachiation_mj.mjcf.hands import HAND1, HAND2, HandSpec
from brachiation_mj.robot.params import (
    FINAL_POSTURE,
    INITIAL_POSTURE,
    PAPER_ROBOT,
    RobotParams,
    bar_spacing,
)
from brachiation_mj.robot.postures import BODY_TURN

#: The hands that can swing (the paper's link numbers).
HAND_CHOICES: tuple[int, int] = (1, 2)
#: Largest body tilt (rad) a gap accepts at either end (see the module docstring).
TILT_LIMIT: float = 0.8


def check_hand(hand: Any) -> int:
    """``hand`` as 1 or 2 (ints, or the strings "1"/"2"), else ParameterError naming it."""
    if isinstance(hand, str) and hand.strip() in ("1", "2"):
        return int(hand.strip())
    if isinstance(hand, (bool, np.bool_)) or not isinstance(hand, (int, np.integer)) or int(hand) not in HAND_CHOICES:
        raise ParameterError(f"hand must be 1 or 2, got {hand!r}")
    return int(hand)


def _pair(
    name: str, value: Any, *, positive: bool, sides: tuple[str, str] = ("rear", "front"), unit: str = "m"
) -> tuple[float, float]:
    """A number or a (rear, front) pair of finite numbers (m; ``sides`` and ``unit`` name them)."""
    if isinstance(value, (tuple, list, np.ndarray)):
        if len(value) != 2:
            raise ParameterError(f"{name} must be a number or a ({sides[0]}, {sides[1]}) pair ({unit}), got {value!r}")
        first, second = value
    else:
        first = second = value
    out = []
    for side, v in zip(sides, (first, second)):
        out.append(check_number(f"{name} ({side})", v, low=0.0 if positive else None, low_open=positive))
    return out[0], out[1]


@dataclass(frozen=True)
class SwingGap:
    """The hand that swings and the gap it swings across (m, relative to the holding bar).

    Build it with :func:`swing_gap` (checks the values and that postures reach the bars)."""

    hand: int = 2
    spacing_rear_m: float = 0.0
    spacing_front_m: float = 0.0
    height_rear_m: float = 0.0
    height_front_m: float = 0.0
    tilt_start_rad: float = 0.0
    tilt_end_rad: float = 0.0

    @property
    def hand_spec(self) -> HandSpec:
        """The moving hand's rule (:mod:`brachiation_mj.mjcf.hands`)."""
        return HAND1 if self.hand == 1 else HAND2

    def planning_robot(self, robot: RobotParams) -> RobotParams:
        """The robot whose link 1 holds: ``robot`` for hand 2, ``robot.mirrored()`` for hand 1."""
        return robot.mirrored() if self.hand == 1 else robot

    def is_paper_gap(self, robot: RobotParams) -> bool:
        """True at the ladder's default gap: X0 = 2 l1 sin 25 deg both ways, equal heights."""
        x0 = bar_spacing(robot)
        return (
            self.spacing_rear_m == x0
            and self.spacing_front_m == x0
            and self.height_rear_m == 0.0
            and self.height_front_m == 0.0
        )

    def postures(self, robot: RobotParams) -> tuple[np.ndarray, np.ndarray]:
        """(initial, final) angles (rad, paper order) of the planning robot (see the module):
        the hanging postures, the body turned by the gap's tilts."""
        if self.is_paper_gap(robot) and robot.l1 == robot.l2:
            q0, q1 = np.array(INITIAL_POSTURE), np.array(FINAL_POSTURE)
        else:
            from brachiation_mj.robot.postures import gap_postures

            q0, q1 = gap_postures(
                self.spacing_rear_m,
                self.spacing_front_m,
                self.height_rear_m,
                self.height_front_m,
                self.planning_robot(robot),
            )
        n = np.array(BODY_TURN)
        if self.tilt_start_rad != 0.0:
            q0 = q0 + self.tilt_start_rad * n
        if self.tilt_end_rad != 0.0:
            q1 = q1 + self.tilt_end_rad * n
        return q0, q1

    def ladder(self, robot: RobotParams):
        """The three-bar :class:`~brachiation_mj.mjcf.ladder.Ladder` of this gap (bar_rear,
        bar_pivot, bar_target); the swing task's own at the default gap."""
        from brachiation_mj.mjcf.ladder import BARS, SWING_LADDER, Ladder

        if self.is_paper_gap(robot):
            return SWING_LADDER
        return Ladder(
            n_bars=3,
            spacings_m=(self.spacing_rear_m, self.spacing_front_m),
            heights_m=(self.height_rear_m, 0.0, self.height_front_m),
            pivot=1,
            names=BARS,
        )

    def to_dict(self) -> dict[str, Any]:
        """The gap as JSON-ready numbers: the hand, both spacings and heights (m) and the start and
        end tilts (rad)."""
        return {
            "hand": self.hand,
            "spacing_rear_m": self.spacing_rear_m,
            "spacing_front_m": self.spacing_front_m,
            "height_rear_m": self.height_rear_m,
            "height_front_m": self.height_front_m,
            "tilt_start_rad": self.tilt_start_rad,
            "tilt_end_rad": self.tilt_end_rad,
        }


def swing_gap(
    hand: Any = 2, spacing: Any = None, height: Any = 0.0, robot: RobotParams = PAPER_ROBOT, tilt: Any = 0.0
) -> SwingGap:
    """The checked :class:`SwingGap`. ``spacing`` (m): a number, a (rear, front) pair, or None
    for the ladder's X0; ``height`` (m, the bars above the holding bar): a number or a pair;
    ``tilt`` (rad): the body's turn from the vertical at the (start, end), a pair or one number
    for both (module docstring). ParameterError naming the value for a hand that is not 1 or 2,
    NaN, a spacing <= 0, a tilt beyond :data:`TILT_LIMIT` or a gap no hanging posture reaches."""
    hand = check_hand(hand)
    if not isinstance(robot, RobotParams):
        raise ParameterError(f"robot must be a RobotParams, got {type(robot).__name__}")
    rear, front = _pair("spacing", bar_spacing(robot) if spacing is None else spacing, positive=True)
    h_rear, h_front = _pair("height", height, positive=False)
    t_start, t_end = _pair("tilt", tilt, positive=False, sides=("start", "end"), unit="rad")
    for side, v in (("start", t_start), ("end", t_end)):
        if abs(v) > TILT_LIMIT:
            raise ParameterError(f"tilt ({side}) must be within +-{TILT_LIMIT} rad, got {v!r}")
    gap = SwingGap(hand, rear, front, h_rear, h_front, t_start + 0.0, t_end + 0.0)
    gap.postures(robot)  # ParameterError naming the offset if no posture reaches a bar
    return gap


def capsules_for(gap: SwingGap, robot: RobotParams):
    """The free model's collision capsules in the planning robot's link frames (module doc):
    a tuple of (geom, link, s0, s1, radius, offset), s measured as in
    :class:`~brachiation_mj.planning.collocation.clearance.Capsule`."""
    from brachiation_mj.mjcf.free import HOOK_ANGLE, HOOK_REACH
    from brachiation_mj.mjcf.loader import make_spec

    spec = make_spec("torque", robot)
    out = []
    for geom, link in (
        ("arm1_collision", 1),
        ("torso_collision", 3),
        ("arm2_collision", 2),
        ("hook1", 1),
        ("hook2", 2),
    ):
        g = spec.geom(geom)
        if abs(float(g.fromto[0]) - float(g.fromto[3])) > 1e-12:
            raise ParameterError(f"collision capsule {geom} must lie along the link or along y")
        s0, s1 = -float(g.fromto[2]), -float(g.fromto[5])
        offset, radius = float(g.fromto[0]), float(g.size[0])
        if geom == "hook1":  # the free model's J hook (mjcf.free's statement of it)
            s0 = s1 = -HOOK_REACH * math.cos(HOOK_ANGLE)
            offset = HOOK_REACH * math.sin(HOOK_ANGLE)
        if gap.hand == 1 and link != 3:
            length = robot.l1 if link == 1 else robot.l2
            s0, s1, offset = length - s0, length - s1, -offset
            link = 2 if link == 1 else 1
        if offset == 0.0:
            offset = 0.0  # no -0.0
        out.append((geom, link, min(s0, s1), max(s0, s1), radius, offset))
    return tuple(out)


def check_swing_task_gap(trajectory, what: str) -> None:
    """ParameterError unless ``trajectory`` (a :class:`~brachiation_mj.planning.trajectory.Trajectory`)
    was planned for the swing task's own scene: hand 2 across the ladder's default gap (X0 both
    ways, the bars level, the body untilted at both ends). Its ``info["gap"]`` (:func:`describe`)
    says which gap it was planned for; a trajectory without one (the paper's method, which
    knows only that scene) passes. ``what`` names the caller in the message (e.g. ``"track"``):
    on the task's scene another gap's swing starts and ends away from its bars, and its
    tracking error or grasp says nothing of it."""
    gap = (trajectory.info or {}).get("gap")
    if gap is None:
        return
    x0 = bar_spacing(trajectory.robot)
    spacing = (float(gap.get("spacing_rear_m", x0)), float(gap.get("spacing_front_m", x0)))
    height = (float(gap.get("height_rear_m", 0.0)), float(gap.get("height_front_m", 0.0)))
    tilt = (float(gap.get("tilt_start_rad", 0.0)), float(gap.get("tilt_end_rad", 0.0)))
    hand = int(gap.get("hand", 2))
    if (
        hand == 2
        and all(math.isclose(s, x0, rel_tol=0.0, abs_tol=1e-12) for s in spacing)
        and height == (0.0, 0.0)
        and tilt == (0.0, 0.0)
    ):
        return
    raise ParameterError(
        f"{what} runs the swing task's scene (hand 2 across X0 = {x0:.5f} m both ways, the bars level, "
        f"the body untilted), but this trajectory was planned for hand {hand}, spacings "
        f"({spacing[0]:.5f}, {spacing[1]:.5f}) m, heights ({height[0]:g}, {height[1]:g}) m, tilt "
        f"({tilt[0]:g}, {tilt[1]:g}) rad; `brachiation-mj ladder` runs either hand over other gaps"
    )


def describe(gap: SwingGap, robot: RobotParams) -> dict[str, Any]:
    """The hand and gap as Trajectory metadata: hand, spacings, heights (m), postures (rad),
    and the frame: for hand 1, q is the mirrored robot's (``mirror_state`` maps it back)."""
    q0, q1 = gap.postures(robot)
    d = gap.to_dict()
    d.update(
        {
            "initial_posture_rad": [float(v) for v in q0],
            "final_posture_rad": [float(v) for v in q1],
            "holding_link": 1 if gap.hand == 2 else 2,
            "frame": "paper" if gap.hand == 2 else "mirrored (link 2 holds; robot.mirrored())",
        }
    )
    return d


__all__ = [
    "HAND_CHOICES",
    "TILT_LIMIT",
    "SwingGap",
    "capsules_for",
    "check_hand",
    "check_swing_task_gap",
    "describe",
    "swing_gap",
]
