"""The ladder model: the free robot (:mod:`brachiation_mj.mjcf.free`) on a ladder of n bars.

The bars' geometry is :class:`~brachiation_mj.mjcf.ladder.Ladder`'s; here the traversals'
ladders are drawn (:func:`ladder_geometry`: the pivot bar 1 at the origin, where hand 1 starts;
:func:`irregular_ladder`: spacings and heights drawn from a RandomState), built into the
dcmotor model with the swing task's touch gap (:func:`ladder_spec`, :func:`ladder_model`), kept
compiled once per ladder (:func:`ladder_model_copy`), and moved to another ladder's bars in
place (:class:`BarMover`). Bars are named ``bar_00`` .. rear to front (:func:`bar_name`);
positions in m.
"""

from __future__ import annotations

import copy

import mujoco
import numpy as np

from brachiation_mj.errors import ParameterError
from brachiation_mj.mjcf import free
from brachiation_mj.mjcf.conventions import COLLISION_GEOMS
from brachiation_mj.mjcf.hands import TOUCH_TOLERANCE
from brachiation_mj.mjcf.ladder import Ladder, bar_positions
from brachiation_mj.mjcf.loader import compile_spec
from brachiation_mj.robot.params import PAPER_MOTOR, PAPER_ROBOT, MotorParams, RobotParams, bar_spacing

#: Bars of the ladder tasks: 20 swings from hanging on bars 0 and 1 to a hand on bar 21.
LADDER_BARS: int = 22
#: Range of each gap's spacing of an irregular ladder, as fractions of X0.
SPACING_RANGE: tuple[float, float] = (0.85, 1.15)
#: Half-width (m) of each bar's height on an irregular ladder.
HEIGHT_RANGE: float = 0.02
#: Spacings within this (m) of the regular one count as regular (the regular swing's plan).
REGULAR_TOL: float = 1e-9


def bar_name(i: int) -> str:
    """Name of bar ``i`` of a ladder built by :func:`ladder_model` (``bar_00`` ...)."""
    return f"bar_{i:02d}"


def ladder_geometry(n_bars: int = LADDER_BARS, spacings_m=None, heights_m=None) -> Ladder:
    """The :class:`~brachiation_mj.mjcf.ladder.Ladder` of ``n_bars`` (>= 3) bars, the pivot bar 1
    at the origin (hand 1 starts there). ParameterError names a bad value."""
    if isinstance(n_bars, bool) or not isinstance(n_bars, (int, np.integer)) or n_bars < 3:
        raise ParameterError(
            f"a ladder needs at least 3 bars (one to leave, one to hold, one to reach), got bars={n_bars!r}"
        )
    return Ladder(n_bars=int(n_bars), spacings_m=spacings_m, heights_m=heights_m, pivot=1)


def irregular_ladder(
    random: np.random.RandomState,
    n_bars: int = LADDER_BARS,
    spacing_range: tuple[float, float] = SPACING_RANGE,
    height_range: float = HEIGHT_RANGE,
    robot: RobotParams = PAPER_ROBOT,
) -> Ladder:
    """A ladder drawn from ``random``: the n - 1 spacings X0 * U(spacing_range), then the n
    heights U(-height_range, height_range) (m), bar 1 (the origin) set to 0."""
    x0 = bar_spacing(robot)
    spacings = x0 * random.uniform(spacing_range[0], spacing_range[1], n_bars - 1)
    heights = random.uniform(-height_range, height_range, n_bars)
    heights[1] = 0.0
    return ladder_geometry(n_bars, tuple(spacings), tuple(heights))


def ladder_spec(ladder: Ladder, robot: RobotParams = PAPER_ROBOT, motor: MotorParams = PAPER_MOTOR) -> mujoco.MjSpec:
    """The free dcmotor model on ``ladder`` as a spec, its collision geoms with the touch gap
    :data:`~brachiation_mj.mjcf.hands.TOUCH_TOLERANCE` (margin 0), as the swing task's."""
    spec = free.make_free_spec("dcmotor", robot, motor, ladder)
    for name in COLLISION_GEOMS:
        geom = spec.geom(name)
        geom.margin = 0.0
        geom.gap = TOUCH_TOLERANCE
    return spec


def ladder_model(ladder: Ladder, robot: RobotParams = PAPER_ROBOT, motor: MotorParams = PAPER_MOTOR) -> mujoco.MjModel:
    """Compile :func:`ladder_spec`."""
    return compile_spec(ladder_spec(ladder, robot, motor), "the ladder model")


_MODELS: dict[tuple, mujoco.MjModel] = {}


def ladder_model_copy(
    ladder: Ladder, robot: RobotParams = PAPER_ROBOT, motor: MotorParams = PAPER_MOTOR
) -> mujoco.MjModel:
    """A fresh copy of :func:`ladder_model` (compiled once per ladder, robot and motor in this
    process): a run writes its model (open hands' contact bits, the hook friction), and a hand
    reads its closed state from the model it is made on."""
    key = (ladder, robot, motor)
    if key not in _MODELS:
        _MODELS[key] = ladder_model(ladder, robot, motor)
    return copy.deepcopy(_MODELS[key])


class BarMover:
    """Moves a compiled ladder model's bars (bodies, their axis sites, the rails) to another
    ladder's positions in place, and back exactly: an irregular ladder per episode without
    recompiling. The bars' names and count are fixed at compile time."""

    def __init__(self, model: mujoco.MjModel, n_bars: int):
        self._m = model
        self.n_bars = n_bars
        self._bodies = np.array([model.body(bar_name(i)).id for i in range(n_bars)])
        self._rails = [
            [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"rail_{side}_{i:02d}") for i in range(n_bars - 1)]
            for side in ("left", "right")
        ]
        self._saved = (model.body_pos.copy(), model.geom_pos.copy(), model.geom_quat.copy(), model.geom_size.copy())

    def restore(self) -> None:
        """The model as compiled."""
        body_pos, geom_pos, geom_quat, geom_size = self._saved
        np.copyto(self._m.body_pos, body_pos)
        np.copyto(self._m.geom_pos, geom_pos)
        np.copyto(self._m.geom_quat, geom_quat)
        np.copyto(self._m.geom_size, geom_size)

    def apply(self, ladder: Ladder, robot: RobotParams = PAPER_ROBOT) -> np.ndarray:
        """Put the bars at ``ladder``'s positions (n_bars must match); returns them (n, 2)."""
        if ladder.n_bars != self.n_bars:
            raise ParameterError(f"the model has {self.n_bars} bars, the ladder {ladder.n_bars}")
        pos = bar_positions(ladder, robot)
        m = self._m
        m.body_pos[self._bodies, 0] = pos[:, 0]
        m.body_pos[self._bodies, 2] = pos[:, 1]
        for rails in self._rails:
            for i, g in enumerate(rails):
                if g < 0:
                    continue
                y = float(m.geom_pos[g, 1])
                a = np.array([pos[i, 0], y, pos[i, 1]])
                b = np.array([pos[i + 1, 0], y, pos[i + 1, 1]])
                v = a - b  # the compiler's orientation of a fromto capsule (z from "to" to "from")
                m.geom_pos[g] = 0.5 * (a + b)
                m.geom_size[g, 1] = 0.5 * float(np.linalg.norm(v))
                quat = np.zeros(4)
                mujoco.mju_quatZ2Vec(quat, v / np.linalg.norm(v))
                m.geom_quat[g] = quat
        return pos


__all__ = [
    "BarMover",
    "HEIGHT_RANGE",
    "LADDER_BARS",
    "REGULAR_TOL",
    "SPACING_RANGE",
    "bar_name",
    "irregular_ladder",
    "ladder_geometry",
    "ladder_model",
    "ladder_model_copy",
    "ladder_spec",
]
