"""The task's grasp rules and outcome statuses as the batched environment applies them.

Every rule and constant comes from the dm_control task (:mod:`brachiation_mj.suite.swing`):
the statuses of ``info["status"]`` (by index, :data:`STATUSES`) and their int8 codes, hand 2's
finger and the geoms that open while it lets go, the release distance, the grasp equality,
and the task's loop over an env's bar contacts (:func:`touch_outcome`) with the contact that
holds the release back (:func:`holds_rear`).
"""

from __future__ import annotations

from collections.abc import Iterable

from brachiation_mj.mjcf.hands import HAND2, grasp_equality
from brachiation_mj.suite.physics import BarContact
from brachiation_mj.suite.swing import (
    DIVERGED,
    GRASPED,
    OTHER_PART,
    PIVOT_BAR,
    REAR_BAR,
    RUNNING,
    TARGET_BAR,
    TIME_LIMIT,
    WRONG_BAR,
)

#: The finger geom of hand 2 that grasps bar_target.
HAND_GEOM: str = HAND2.finger_geoms[0]
#: Link 2's geoms, opened (colliding with nothing) while the hand lets go of bar_rear.
LINK2_GEOMS: tuple[str, ...] = tuple(HAND2.open_geoms)
#: The name of the equality that holds hook2_tip on bar_target's axis after a grasp.
GRASP_EQUALITY: str = grasp_equality(HAND2, TARGET_BAR)
#: Distance (m) of hook2_tip from bar_rear's axis beyond which the hand has let go.
RELEASE_DISTANCE: float = float(HAND2.release_distance_m)

#: Statuses of ``info["status"]``, by index (the values of ``Outcome.status``).
STATUSES: tuple[str, ...] = (RUNNING, GRASPED, WRONG_BAR, OTHER_PART, DIVERGED, TIME_LIMIT)
#: The int8 code of each status (its index in :data:`STATUSES`).
CODE: dict[str, int] = {s: i for i, s in enumerate(STATUSES)}
#: Codes of the statuses the batched step sets.
RUNNING_CODE, GRASPED_CODE, WRONG_BAR_CODE = CODE[RUNNING], CODE[GRASPED], CODE[WRONG_BAR]
OTHER_PART_CODE, DIVERGED_CODE, TIME_LIMIT_CODE = CODE[OTHER_PART], CODE[DIVERGED], CODE[TIME_LIMIT]
#: Returned by :func:`touch_outcome` where the hand touches bar_target: a grasp if it is slow
#: and close enough (the env checks the capture radius and speed).
TOUCHES_TARGET = -1


def holds_rear(contacts: Iterable[BarContact]) -> bool:
    """Whether link 2 still touches bar_rear: the hand has not let go, whatever its distance."""
    return any(c.part in LINK2_GEOMS and c.bar == REAR_BAR for c in contacts)


def touch_outcome(contacts: Iterable[BarContact], released: bool) -> int | None:
    """The task's loop over an env's bar contacts (after the release update): the status code
    the contacts end the episode with (other part on a bar, wrong bar), :data:`TOUCHES_TARGET`
    where the finger touches bar_target (and nothing ends the episode), else None."""
    grasp = False
    for c in contacts:
        if c.bar == REAR_BAR and c.part in LINK2_GEOMS and not released:
            continue  # link 2 still on the bar it starts from
        if c.part != HAND_GEOM:
            return OTHER_PART_CODE
        if c.bar == PIVOT_BAR or (c.bar == REAR_BAR and released):
            return WRONG_BAR_CODE
        if c.bar == TARGET_BAR:
            grasp = True
    return TOUCHES_TARGET if grasp else None


__all__ = [
    "CODE",
    "DIVERGED_CODE",
    "GRASPED_CODE",
    "GRASP_EQUALITY",
    "HAND_GEOM",
    "LINK2_GEOMS",
    "OTHER_PART_CODE",
    "RELEASE_DISTANCE",
    "RUNNING_CODE",
    "STATUSES",
    "TIME_LIMIT_CODE",
    "TOUCHES_TARGET",
    "WRONG_BAR_CODE",
    "holds_rear",
    "touch_outcome",
]
