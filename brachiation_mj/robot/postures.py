"""Hanging postures for any gap of a ladder: both hooks on their bars, the body hanging.

The paper's postures (initial (-25, -155, +25) deg, final (+25, +155, -25) deg) are the
robot with hook 1 on the pivot bar, hook 2 on a bar X = 2 l1 sin 25 deg behind (initial) or
ahead (final) at the same height, and link 3 (the body) hanging straight down: its absolute
angle theta1 + theta3 is zero. :func:`hanging_posture` is that rule for any bar offset:

- the shoulder S is the lower intersection of the circle of radius l1 about hook 1 (the
  origin) and the circle of radius l2 about hook 2's bar P = (dx, dz);
- theta1 = phi1, the absolute angle of link 1 (S = l1 (sin phi1, -cos phi1));
- theta3 = -theta1, so the body hangs vertically;
- theta2 = phi2 - phi3 = phi2, link 2's absolute angle (P - S = l2 (sin phi2, -cos phi2)).

For a swing of hand 1 the same rule holds for the mirrored robot (``RobotParams.mirrored()``:
link 2 holds), with offsets measured from the holding hook. Offsets in metres, angles in
radians, paper order (theta1, theta2, theta3).
"""

from __future__ import annotations

import math

import numpy as np

from brachiation_mj.checks import check_number
from brachiation_mj.errors import ParameterError
from brachiation_mj.robot.params import PAPER_ROBOT, RobotParams

#: The closest the bars may come to the arms' full stretch (l1 + l2) or fold (``|l1 - l2|``), in
#: metres: a posture at the very edge has no room for the body to hang or the arm to move.
REACH_MARGIN: float = 0.005


#: The direction in (theta1, theta2, theta3) that turns the body about the shoulder with both
#: hooks fixed: theta3 by +d, theta2 by -d keep theta1 and phi2 = theta1 + theta2 + theta3, and
#: turn the body's absolute angle phi3 = theta1 + theta3 by d.
BODY_TURN: tuple[float, float, float] = (0.0, -1.0, 1.0)


def hanging_posture(dx: float, dz: float, robot: RobotParams = PAPER_ROBOT) -> np.ndarray:
    """(theta1, theta2, theta3) with hook 1 at the origin, hook 2 at (dx, dz), the body vertical.

    ParameterError naming the offset when no posture reaches it (the bars farther apart than
    l1 + l2 - REACH_MARGIN, or closer than ``|l1 - l2| + REACH_MARGIN``).
    """
    dx = check_number("dx", dx)
    dz = check_number("dz", dz)
    d = math.hypot(dx, dz)
    far, near = robot.l1 + robot.l2 - REACH_MARGIN, abs(robot.l1 - robot.l2) + REACH_MARGIN
    if not (near <= d <= far):
        raise ParameterError(
            f"no hanging posture reaches a bar at (dx={dx:g} m, dz={dz:g} m): its distance {d:.4f} m "
            f"from the holding bar must be within [{near:.4f}, {far:.4f}] m for l1={robot.l1:g} m, "
            f"l2={robot.l2:g} m"
        )
    # shoulder: the lower intersection of |S| = l1 and |S - P| = l2
    a = (robot.l1**2 - robot.l2**2 + d * d) / (2.0 * d)  # along P from the origin
    h = math.sqrt(max(robot.l1**2 - a * a, 0.0))
    ux, uz = dx / d, dz / d
    candidates = [(a * ux - h * uz, a * uz + h * ux), (a * ux + h * uz, a * uz - h * ux)]
    sx, sz = min(candidates, key=lambda s: s[1])
    phi1 = math.atan2(sx, -sz)
    phi2 = math.atan2(dx - sx, -(dz - sz))
    return np.array([phi1, phi2, -phi1])


def gap_postures(
    spacing_rear: float,
    spacing_front: float,
    height_rear: float = 0.0,
    height_front: float = 0.0,
    robot: RobotParams = PAPER_ROBOT,
) -> tuple[np.ndarray, np.ndarray]:
    """(initial, final) postures of one swing of hand 2 about the holding bar.

    Hand 2 leaves the bar ``spacing_rear`` behind (and ``height_rear`` above) the holding bar
    and arrives on the bar ``spacing_front`` ahead (``height_front`` above). Spacings in m, > 0.
    ``gap_postures(X, X) == (INITIAL_POSTURE, FINAL_POSTURE)`` for the paper's X.
    """
    for name, value in (("spacing_rear", spacing_rear), ("spacing_front", spacing_front)):
        check_number(name, value, low=0.0, low_open=True)
    return (hanging_posture(-spacing_rear, height_rear, robot), hanging_posture(spacing_front, height_front, robot))
