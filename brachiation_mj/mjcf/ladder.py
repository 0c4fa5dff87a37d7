"""The ladder: its bars' geometry stated once, and built into a spec with ``mujoco.MjSpec``.

As dm_control's ``cartpole._make_model(n_poles)`` builds its poles, :func:`add_bars` adds the
bars of a :class:`Ladder` to a spec, and :func:`bar_positions` gives the same bars' (x, z) to
anyone who draws or plans around them (figures, collocation). Nothing else holds a bar position.

A ladder is ``n_bars`` horizontal bars along y, ``spacings_m[i]`` (m) apart in x between bar
``i`` and bar ``i + 1``, bar ``i`` ``heights_m[i]`` (m) above the pivot bar. The pivot bar
(index ``pivot``) is the world origin: the pinned robot's hook hangs there. Defaults: every gap
X = 2 l1 sin 25 deg (:func:`~brachiation_mj.robot.params.bar_spacing`, from the robot's postures,
so changing l1 moves the bars), every bar at the same height.

The swing task's scene is :data:`SWING_LADDER`: three bars, ``bar_rear``, ``bar_pivot``,
``bar_target``, at x = -X, 0, +X. Each bar is a body at its axis holding one collision capsule
of the same name (radius :data:`~brachiation_mj.robot.params.BAR_RADIUS`, along y); two
visual side rails (group :data:`RAIL_GROUP`, 4: no collision, no mass) join the bars' ends.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from brachiation_mj.checks import check_int
from brachiation_mj.errors import ParameterError
from brachiation_mj.robot.params import BAR_RADIUS, PAPER_ROBOT, RobotParams, bar_spacing

#: The swing task's bars, rear to front.
BARS: tuple[str, str, str] = ("bar_rear", "bar_pivot", "bar_target")
#: Half the bars' length along y (m): the rails sit at y = +-this.
BAR_HALF_LENGTH: float = 0.15
#: Contact of a bar: it collides with robot collision geoms (contype 2) only.
BAR_CONTYPE, BAR_CONAFFINITY = 0, 2
BAR_FRICTION: tuple[float, float, float] = (0.3, 0.005, 0.0001)
BAR_RGBA: tuple[float, float, float, float] = (0.6, 0.6, 0.62, 1.0)
#: Side rails: visual only, in a group of their own that MuJoCo hides by default (it shows
#: groups 0-2): seen from the side the near rail would cover the bars and the hands. Show them
#: with group 4 in the viewer (``opt.geomgroup[4] = 1``).
RAIL_RADIUS: float = 0.012
RAIL_GROUP: int = 4
RAIL_RGBA: tuple[float, float, float, float] = (0.45, 0.33, 0.22, 1.0)
RAIL_SIDES: tuple[tuple[str, float], ...] = (("left", BAR_HALF_LENGTH), ("right", -BAR_HALF_LENGTH))


def _float_array(name: str, values, length: int) -> tuple[float, ...]:
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"{name} must be an array of {length} numbers (m), got {values!r}") from exc
    if arr.ndim != 1 or arr.size != length:
        raise ParameterError(f"{name} must have {length} entries, got shape {arr.shape}: {values!r}")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise ParameterError(f"{name}[{bad[0]}] must be a finite number (m), got {arr[bad[0]]!r}")
    return tuple(float(v) for v in arr)


@dataclass(frozen=True)
class Ladder:
    """A ladder of ``n_bars`` bars (see the module docstring). ``None`` arrays take the defaults;
    ``names`` default to ``bar_00``, ``bar_01`` ... rear to front."""

    n_bars: int = 3
    spacings_m: tuple[float, ...] | None = None
    heights_m: tuple[float, ...] | None = None
    pivot: int = 1
    names: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        n = check_int("n_bars", self.n_bars, low=2)
        check_int("pivot", self.pivot, low=0, high=n - 1)
        if self.spacings_m is not None:
            gaps = _float_array("spacings_m", self.spacings_m, n - 1)
            for i, g in enumerate(gaps):
                if g <= 0.0:
                    raise ParameterError(f"spacings_m[{i}] must be > 0 m, got {g!r}")
            object.__setattr__(self, "spacings_m", gaps)
        if self.heights_m is not None:
            heights = _float_array("heights_m", self.heights_m, n)
            if heights[self.pivot] != 0.0:
                raise ParameterError(
                    f"heights_m[{self.pivot}] (the pivot bar, the world origin) must be 0 m, "
                    f"got {heights[self.pivot]!r}"
                )
            object.__setattr__(self, "heights_m", heights)
        if self.names is not None:
            names = tuple(self.names)
            if len(names) != n or not all(isinstance(s, str) and s for s in names):
                raise ParameterError(f"names must be {n} non-empty strings, got {self.names!r}")
            if len(set(names)) != n:
                raise ParameterError(f"names must be distinct, got {self.names!r}")
            object.__setattr__(self, "names", names)

    @property
    def bar_names(self) -> tuple[str, ...]:
        """The bars' names (body and geom), rear to front."""
        if self.names is not None:
            return self.names
        return tuple(f"bar_{i:02d}" for i in range(self.n_bars))

    @property
    def pivot_name(self) -> str:
        """The name of the bar hand 1 starts on (``bar_names[pivot]``)."""
        return self.bar_names[self.pivot]

    def gaps(self, robot: RobotParams = PAPER_ROBOT) -> np.ndarray:
        """The (n_bars - 1) spacings (m): the given ones, else X = 2 l1 sin 25 deg each."""
        if self.spacings_m is not None:
            return np.array(self.spacings_m)
        return np.full(self.n_bars - 1, bar_spacing(robot))


#: The swing task's scene: bar_rear, bar_pivot (the hook's pivot, the origin), bar_target.
SWING_LADDER = Ladder(n_bars=3, pivot=1, names=BARS)


def _check_ladder(ladder) -> Ladder:
    if not isinstance(ladder, Ladder):
        raise ParameterError(f"ladder must be a Ladder, got {type(ladder).__name__}")
    return ladder


def bar_positions(ladder: Ladder = SWING_LADDER, robot: RobotParams = PAPER_ROBOT) -> np.ndarray:
    """The bars' axes (x, z) in m, shape (n_bars, 2), rear to front; the pivot bar at (0, 0).

    The one source of bar positions: :func:`add_bars` puts the bars exactly there."""
    ladder = _check_ladder(ladder)
    if not isinstance(robot, RobotParams):
        raise ParameterError(f"robot must be a RobotParams, got {type(robot).__name__}")
    x = np.concatenate([[0.0], np.cumsum(ladder.gaps(robot))])
    x = x - x[ladder.pivot]
    z = np.zeros(ladder.n_bars) if ladder.heights_m is None else np.array(ladder.heights_m)
    return np.stack([x, z], axis=-1)


def bar_position_dict(
    ladder: Ladder = SWING_LADDER, robot: RobotParams = PAPER_ROBOT
) -> dict[str, tuple[float, float]]:
    """``{name: (x, z)}`` of :func:`bar_positions`."""
    pos = bar_positions(ladder, robot)
    return {name: (float(p[0]), float(p[1])) for name, p in zip(ladder.bar_names, pos)}


def add_bars(
    spec: mujoco.MjSpec, ladder: Ladder = SWING_LADDER, robot: RobotParams = PAPER_ROBOT, rails: bool = True
) -> tuple[str, ...]:
    """Add ``ladder``'s bars (and its visual side rails) to ``spec``'s world; returns the names.

    Each bar: a body at its axis (x, 0, z) named as the bar, with one capsule geom of the same
    name along y (radius BAR_RADIUS, half-length BAR_HALF_LENGTH, massless, colliding with the
    robot's collision geoms only). A capsule is the bar's cylinder with rounded ends; the robot
    touches only its straight part. Rails: one massless visual capsule per side and gap,
    ``rail_<side>_<i>`` from bar i's end to bar i+1's.
    """
    pos = bar_positions(ladder, robot)
    names = ladder.bar_names
    world = spec.worldbody
    for name, (x, z) in zip(names, pos):
        body = world.add_body(name=name, pos=[x, 0.0, z])
        body.add_geom(
            name=name,
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            size=[BAR_RADIUS, 0.0, 0.0],
            fromto=[0.0, -BAR_HALF_LENGTH, 0.0, 0.0, BAR_HALF_LENGTH, 0.0],
            contype=BAR_CONTYPE,
            conaffinity=BAR_CONAFFINITY,
            condim=3,
            friction=list(BAR_FRICTION),
            density=0.0,
            rgba=list(BAR_RGBA),
        )
    if rails:
        for side, y in RAIL_SIDES:
            for i in range(len(names) - 1):
                (x0, z0), (x1, z1) = pos[i], pos[i + 1]
                world.add_geom(
                    name=f"rail_{side}_{i:02d}",
                    type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                    size=[RAIL_RADIUS, 0.0, 0.0],
                    fromto=[x0, y, z0, x1, y, z1],
                    contype=0,
                    conaffinity=0,
                    group=RAIL_GROUP,
                    density=0.0,
                    rgba=list(RAIL_RGBA),
                )
    return names


__all__ = [
    "BARS",
    "BAR_HALF_LENGTH",
    "Ladder",
    "SWING_LADDER",
    "add_bars",
    "bar_position_dict",
    "bar_positions",
]
