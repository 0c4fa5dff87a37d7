"""The robot's two hands, described once: the hand rule every user applies.

Each link end carries a passive J hook (the hand): a finger geom that curls over a bar
(``hook1``, ``hook2``) beside the end of the forearm's collision capsule (``arm1_collision``,
``arm2_collision``); both mouths face +x, the direction of travel. A hand lets go of a bar by
*opening*: the finger and the forearm's end make no contact (contype and conaffinity 0)
until the hand has *released* the bar, i.e. its tip site is farther than
:attr:`HandSpec.release_distance_m` from the bar's axis and none of its opened geoms
touches the bar; then it closes again, ready to catch the next bar. A closed hand grasps a
bar when its finger touches it with the tip within :attr:`HandSpec.capture_radius_m` of the
bar's axis, moving slower than :attr:`HandSpec.max_grasp_speed_mps`.

The opened geoms are the finger *and* the forearm's end (:attr:`HandSpec.open_geoms`): on
bar_rear the forearm rests 34 mm from the finger with the bar between them, so the hand can
only lift off with both out of the way. The dm_control task
(:mod:`brachiation_mj.suite.swing`) and the verification (:mod:`brachiation_mj.sim.verification`)
apply this rule through :class:`brachiation_mj.sim.hands.Hand`; the planner (which may not
import ``sim``) reads this description: the finger is exempt from the bar it lets go of until
the tip is :attr:`HandSpec.release_distance_m` from it.

On the free model (:mod:`brachiation_mj.mjcf.free`) each hand can hold any bar: a grasp is
the connect equality :func:`grasp_equality` between the hand's tip site and the bar's axis site
(:func:`grasp_site`), and while the hand holds, the hook's viscous friction mu1 acts through
the hand's tendon :attr:`HandSpec.hook_tendon` (the holding link's absolute rotation).

Pure data: no MuJoCo model is needed to read it.
"""

from __future__ import annotations

from dataclasses import dataclass

from brachiation_mj.robot.params import HAND_RELEASE_DISTANCE

#: Largest distance (m) of the tip from the bar's axis at which a finger's touch is a grasp:
#: half the bar radius, so the hook's throat (0.014 m beyond the tip) closes over the bar.
CAPTURE_RADIUS: float = 0.005
#: Largest speed (m/s) of the tip at the touch for a grasp. The planned swing arrives at
#: rest; a hook meeting the bar faster than this would bounce off rather than settle.
MAX_GRASP_SPEED: float = 0.2
#: Contact gap (m) on the robot's collision geoms (margin 0): in MuJoCo 4 a geom this close
#: to a bar is listed in data.contact (touching) with no contact force until it penetrates.
#: Along link 2 the finger and the forearm's end are 34 mm apart and the bar between them
#: takes 32 mm (bar diameter plus the two capsule radii): 0.5 mm keeps "touching" distinct
#: from a hand passing 1 mm from the bar.
TOUCH_TOLERANCE: float = 0.0005


@dataclass(frozen=True)
class HandSpec:
    """One hand: MJCF names and the numbers of the hand rule (m, m/s)."""

    index: int  # 1 (link 1's end, on bar_pivot at the start) or 2 (link 2's end)
    tip_site: str  # the hook's tip (the link's end); held on a bar's axis by a grasp
    finger_geoms: tuple[str, ...]  # the J hook's finger: the only part that may grasp
    forearm_geoms: tuple[str, ...]  # the forearm's collision capsule beside the finger
    release_distance_m: float = HAND_RELEASE_DISTANCE
    capture_radius_m: float = CAPTURE_RADIUS
    max_grasp_speed_mps: float = MAX_GRASP_SPEED
    #: free model: the tendon whose damping is mu1 while the hand holds (``hand<index>_hook``)
    hook_tendon: str = ""

    def __post_init__(self) -> None:
        if not self.hook_tendon:
            object.__setattr__(self, "hook_tendon", f"hand{self.index}_hook")

    @property
    def open_geoms(self) -> tuple[str, ...]:
        """The geoms that make no contact while the hand lets go: finger and forearm."""
        return (*self.finger_geoms, *self.forearm_geoms)

    @property
    def name(self) -> str:
        """``hand1`` or ``hand2``: the prefix of the hand's grasp equalities."""
        return f"hand{self.index}"

    @property
    def link(self) -> int:
        """The paper's link number the hand ends (1 or 2)."""
        return self.index


#: Link 1's hand: hangs on bar_pivot in the paper's swing.
HAND1 = HandSpec(index=1, tip_site="hook1_tip", finger_geoms=("hook1",), forearm_geoms=("arm1_collision",))
#: Link 2's hand: lets go of bar_rear and catches bar_target in the paper's swing.
HAND2 = HandSpec(index=2, tip_site="hook2_tip", finger_geoms=("hook2",), forearm_geoms=("arm2_collision",))
#: Both hands, by index - 1.
HANDS: tuple[HandSpec, HandSpec] = (HAND1, HAND2)


#: Each hand by its name (``hand1``, ``hand2``).
BY_NAME: dict[str, HandSpec] = {h.name: h for h in HANDS}


def hand_spec(hand) -> HandSpec:
    """``hand`` as a HandSpec: a HandSpec, its name (``hand1``/``hand2``) or index (1/2)."""
    from brachiation_mj.errors import ParameterError

    if isinstance(hand, HandSpec):
        return hand
    if isinstance(hand, str) and hand in BY_NAME:
        return BY_NAME[hand]
    if isinstance(hand, int) and not isinstance(hand, bool) and hand in (1, 2):
        return HANDS[hand - 1]
    raise ParameterError(f"hand must be one of hand1, hand2 (or 1, 2); got {hand!r}")


def grasp_site(bar: str) -> str:
    """Name of the site on ``bar``'s axis that a grasp holds a tip on: ``<bar>_axis``."""
    return f"{bar}_axis"


def grasp_equality(hand, bar: str) -> str:
    """Name of the (inactive until the grasp) connect equality holding ``hand`` (a HandSpec or
    its name) on ``bar``: ``hand<index>_on_<bar>``."""
    return f"{hand_spec(hand).name}_on_{bar}"


def add_grasp(spec, hand: HandSpec, bar: str, timeconst_s: float) -> None:
    """Add to an ``mujoco.MjSpec`` the site on ``bar``'s axis (if missing) and the inactive
    connect equality between ``hand``'s tip and it, critically damped with time constant
    ``timeconst_s`` (s)."""
    import mujoco

    site = grasp_site(bar)
    if spec.site(site) is None:
        spec.body(bar).add_site(name=site, pos=[0.0, 0.0, 0.0], size=[0.003, 0.0, 0.0])
    spec.add_equality(
        name=grasp_equality(hand, bar),
        type=mujoco.mjtEq.mjEQ_CONNECT,
        objtype=mujoco.mjtObj.mjOBJ_SITE,
        name1=hand.tip_site,
        name2=site,
        active=False,
        solref=[timeconst_s, 1.0],
    )


__all__ = [
    "BY_NAME",
    "CAPTURE_RADIUS",
    "HAND1",
    "HAND2",
    "HANDS",
    "MAX_GRASP_SPEED",
    "TOUCH_TOLERANCE",
    "HandSpec",
    "add_grasp",
    "grasp_equality",
    "grasp_site",
    "hand_spec",
]
