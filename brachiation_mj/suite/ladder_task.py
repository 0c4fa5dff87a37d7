"""The ladder tasks: brachiate hand over hand to the last bar of a 22-bar ladder.

``suite.load("brachiation", "ladder")``: the regular ladder (22 bars, X0 = 0.24934 m apart, all
at one height); ``"ladder_irregular"``: each gap's spacing uniform in X0 * [0.85, 1.15] and each
bar's height uniform in +-0.02 m (bar 1, the origin, at 0), drawn from the task's RandomState at
every reset (before the start noise). The model is compiled once; an irregular reset moves the
bars (bodies, axis sites, rails) in place (:class:`~brachiation_mj.mjcf.ladder_model.BarMover`).

The robot is the free model (:mod:`brachiation_mj.mjcf.free`) and the hands follow the ladder's
rules of :mod:`brachiation_mj.sim.traversal`, the gait's: the episode starts as the swing task
(hand 1 on bar 1, hand 2 just letting go of bar 0, the same seeded start noise); a hand catches
the bar after next by the swing task's contact-based grasp; both hold for the dwell (0.1 s),
then the rear hand lets go by itself. The agent only drives the motors: actions are the supply
fractions of (shoulder2_motor, shoulder1_motor) = (U2, U3), clipped to [-1, 1].

**Observations**: ``orientations`` (sin, cos of theta1, theta2, theta3), ``velocity`` (rad/s),
``root_position`` / ``root_velocity`` (hand 1's slides x, z: m, m/s), ``holding`` (per hand 1
if it holds a bar), ``held_bars`` (per hand the index of the bar held, -1 if none),
``hand_to_next_bar`` / ``hand_velocity`` (the free hand's tip to the bar it is to catch, and its
velocity; in a dwell the hand that lets go next), ``next_gap`` (spacing and height of the gap to
that bar, m), ``bars_reached`` (swings completed), ``time_remaining`` (s).

**Reward** (in [0, 1]): 1 at the step a new bar is caught; otherwise the shaping term
:data:`SHAPING_WEIGHT` * g(d), g a Gaussian of the free hand's distance d to its next bar
(1 on the axis, 0.1 at twice the spacing, as the swing task's reward), so at most 0.1 per step.

**Ends** (discount 0): the last bar held (success), a fall, a hook on a wrong bar, any other part
on a bar, divergence; at the time limit (1.2 s per swing: 24 s) the episode ends with
discount 1. :attr:`LadderTask.outcome` lists every swing (hand, from and to bar, spacing,
height, grasp time, impact speed, energy).

**Another robot** (``task_kwargs={"params": PARAMS}``: a
:class:`~brachiation_mj.sysid.plant.Plant`, a parameter file's path or a RobotParams; None, the
default, is the paper's robot): the model is built from its robot and its two motors
(:meth:`Plant.ladder_model <brachiation_mj.sysid.plant.Plant.ladder_model>`) and its actions
reach the motors its sensing delay later (:class:`~brachiation_mj.sim.sensing.DelayLine`).
"""

from __future__ import annotations

import collections
import dataclasses
import math
from typing import Any

import mujoco
import numpy as np
from dm_control import mujoco as dm_mujoco
from dm_control.rl import control
from dm_control.suite import base
from dm_env import specs

from brachiation_mj.checks import check_environment_kwargs, check_int, check_nonnegative, check_positive, check_random
from brachiation_mj.errors import ParameterError
from brachiation_mj.mjcf.conventions import ACTUATORS
from brachiation_mj.mjcf.hands import CAPTURE_RADIUS, MAX_GRASP_SPEED
from brachiation_mj.mjcf.ladder import Ladder
from brachiation_mj.mjcf.ladder_model import (
    HEIGHT_RANGE,
    LADDER_BARS,
    SPACING_RANGE,
    BarMover,
    irregular_ladder,
    ladder_geometry,
    ladder_model,
)
from brachiation_mj.planning.overrides import with_overrides
from brachiation_mj.robot.params import DT, PAPER_ROBOT
from brachiation_mj.sim import traversal as tv
from brachiation_mj.sim.scenario import ANGLE_NOISE, VELOCITY_NOISE
from brachiation_mj.sim.sensing import DelayLine
from brachiation_mj.suite.physics import LadderPhysics, apply_action
from brachiation_mj.suite.reward import gaussian_reward, reward_margin
from brachiation_mj.suite.swing import SUITE
from brachiation_mj.sysid.params_file import as_plant
from brachiation_mj.sysid.plant import Plant

#: Weight of the shaping term of the reward (see the module docstring).
SHAPING_WEIGHT: float = 0.1


def regular_ladder(n_bars: int = LADDER_BARS) -> Ladder:
    """The regular ladder of ``n_bars`` bars (:func:`~brachiation_mj.mjcf.ladder_model.ladder_geometry`)."""
    return ladder_geometry(n_bars)


def _environment(task: LadderTask, time_limit: float | None, environment_kwargs) -> control.Environment:
    kwargs = check_environment_kwargs(environment_kwargs)
    if "n_sub_steps" not in kwargs:
        kwargs.setdefault("control_timestep", DT)
    # from the compiled model, not its XML (which rounds positions to 6 digits): the gait's model
    ladder = regular_ladder(task.n_bars)
    model = ladder_model(ladder) if task.plant is None else task.plant.ladder_model(ladder)
    physics = LadderPhysics.from_model(dm_mujoco.wrapper.MjModel(model))
    limit = task.time_limit if time_limit is None else time_limit
    return control.Environment(physics, task, time_limit=limit, **kwargs)


@dataclasses.dataclass(frozen=True)
class LadderOptions:
    """The ladder tasks' options (``suite.load(..., task_kwargs={...})`` takes the same names):
    ``bars`` on the ladder (>= 3), the ``dwell_s`` both hands hold (s), the start noise
    (``angle_noise`` rad, ``velocity_noise`` rad/s, as the swing task's), and the grasp's
    ``capture_radius`` (m) and ``max_grasp_speed`` (m/s). Checked on construction."""

    bars: int = LADDER_BARS
    dwell_s: float = tv.DWELL_TIME
    angle_noise: float = ANGLE_NOISE
    velocity_noise: float = VELOCITY_NOISE
    capture_radius: float = CAPTURE_RADIUS
    max_grasp_speed: float = MAX_GRASP_SPEED

    def __post_init__(self) -> None:
        set_field = object.__setattr__
        set_field(self, "bars", check_int("bars", self.bars, low=3))
        set_field(self, "dwell_s", check_nonnegative("dwell_s", self.dwell_s))
        set_field(self, "angle_noise", check_nonnegative("angle_noise", self.angle_noise))
        set_field(self, "velocity_noise", check_nonnegative("velocity_noise", self.velocity_noise))
        set_field(self, "capture_radius", check_positive("capture_radius", self.capture_radius))
        set_field(self, "max_grasp_speed", check_positive("max_grasp_speed", self.max_grasp_speed))


@SUITE.add("benchmarking")
def ladder(
    options: LadderOptions | None = None,
    *,
    time_limit: float | None = None,
    random=None,
    environment_kwargs=None,
    params=None,
    **overrides: Any,
) -> control.Environment:
    """Brachiate the regular ladder from bars 0 and 1 to bar ``bars - 1`` (time limit: 1.2 s
    per swing unless given); ``options`` (:class:`LadderOptions`, default its defaults) with
    the fields ``overrides`` names replaced; ``params``: the robot simulated (None: the paper's,
    a Plant, a parameter file's path or a RobotParams)."""
    opts = with_overrides(LadderOptions, options, overrides)
    task = LadderTask(False, opts, time_limit, random=random, params=params)
    return _environment(task, time_limit, environment_kwargs)


@SUITE.add("benchmarking")
def ladder_irregular(
    options: LadderOptions | None = None,
    *,
    time_limit: float | None = None,
    random=None,
    environment_kwargs=None,
    params=None,
    **overrides: Any,
) -> control.Environment:
    """The same on a ladder drawn at every reset (module docstring)."""
    task = LadderTask(True, with_overrides(LadderOptions, options, overrides), time_limit, random=random, params=params)
    return _environment(task, time_limit, environment_kwargs)


class LadderTask(base.Task):
    """Brachiate to the last bar (see the module docstring): the regular ladder, or with
    ``irregular`` one drawn at every reset; ``options`` (:class:`LadderOptions`), the
    ``time_limit`` (s; default 1.2 s per swing) and the task's ``random``."""

    def __init__(
        self,
        irregular: bool = False,
        options: LadderOptions | None = None,
        time_limit: float | None = None,
        random=None,
        params=None,
    ):
        """``params``: None (the paper's robot), a Plant, a parameter file's path or a RobotParams."""
        opts = LadderOptions() if options is None else options
        if not isinstance(opts, LadderOptions):
            raise ParameterError(f"options must be a LadderOptions, got {opts!r}")
        self._plant = None if params is None else as_plant(params, "params")
        robot = PAPER_ROBOT if self._plant is None else self._plant.robot
        self._robot = robot
        self._delay_line = DelayLine(self._plant.delay, DT) if self._plant is not None and self._plant.delay else None
        self.irregular = bool(irregular)
        self.options = opts
        self.n_bars = opts.bars
        self.dwell_s = opts.dwell_s
        self._angle_noise = opts.angle_noise
        self._velocity_noise = opts.velocity_noise
        self._capture_radius = opts.capture_radius
        self._max_grasp_speed = opts.max_grasp_speed
        self._time_limit = (
            (self.n_bars - 2) * tv.SWING_TIME_LIMIT if time_limit is None else check_positive("time_limit", time_limit)
        )
        self._reward_margin = reward_margin(robot)
        self._trav: tv.Traversal | None = None
        self._mover: BarMover | None = None
        self._physics_id: int | None = None
        self._in_reset = False
        self._new_grasp = False
        self.ladder: Ladder = regular_ladder(self.n_bars)
        super().__init__(random=check_random(random))

    @property
    def time_limit(self) -> float:
        """s"""
        return self._time_limit

    @property
    def plant(self) -> Plant | None:
        """The robot simulated (None: the paper's, no delay)."""
        return self._plant

    @property
    def traversal(self) -> tv.Traversal | None:
        """The ladder's rules on the current physics (None before the first episode)."""
        return self._trav

    @property
    def outcome(self) -> tv.TraversalOutcome:
        """The episode's outcome so far (status ``running`` until it ends), every swing listed."""
        if self._trav is None:
            return tv.TraversalOutcome()
        return self._trav.outcome()

    def action_spec(self, physics) -> specs.BoundedArray:
        """The action: one supply fraction in [-1, 1] per motor, in actuator order."""
        n = len(ACTUATORS)
        return specs.BoundedArray(
            shape=(n,), dtype=float, minimum=np.full(n, -1.0), maximum=np.full(n, 1.0), name="\t".join(ACTUATORS)
        )

    def _bind(self, physics: LadderPhysics) -> tv.Traversal:
        m, d = physics.model.ptr, physics.data.ptr
        if self._trav is None or self._physics_id != id(d):
            # made once per physics, on the model as compiled (a hand reads its closed state)
            self._mover = BarMover(m, self.n_bars)
            self._trav = tv.Traversal(
                m, d, self.n_bars, self.dwell_s, self._capture_radius, self._max_grasp_speed, self._robot
            )
            self._physics_id = id(d)
        return self._trav

    def initialize_episode(self, physics: LadderPhysics) -> None:
        """Draw the ladder (irregular task), then the start noise; hand 2 just let go of bar 0."""
        trav = self._bind(physics)
        mover = self._mover
        assert mover is not None  # made with the traversal by _bind
        m, d = physics.model.ptr, physics.data.ptr
        if self.irregular:
            self.ladder = irregular_ladder(self.random, self.n_bars, robot=self._robot)
            mover.apply(self.ladder)
        else:
            mover.restore()
        posture = tv.start_posture(self.ladder, self._robot)
        mujoco.mj_resetData(m, d)
        for hand in trav.hands.values():  # the start's penetration check sees both hands closed,
            hand.close()  # whatever the last episode left: the same seed, the same start
        tv.start_state(m, d, posture, self.random, self._angle_noise, self._velocity_noise)
        trav.start()
        if self._delay_line is not None:
            self._delay_line.reset()
        self._new_grasp = False
        self._in_reset = True
        try:
            super().initialize_episode(physics)
        finally:
            self._in_reset = False

    def before_step(self, action, physics: LadderPhysics) -> None:
        """Apply ``action`` as the motors' supply fractions, through the sensing delay
        (:func:`~brachiation_mj.suite.physics.apply_action`)."""
        apply_action(action, physics, self._delay_line)

    def after_step(self, physics: LadderPhysics) -> None:
        """Advance the traversal's rules by one step and stop it at the time limit."""
        if self._in_reset or self._trav is None:
            return
        trav = self._trav
        events = trav.after_step(physics.divergence)
        self._new_grasp = "grasp" in events
        if trav.phase != tv.DONE and physics.time() >= self._time_limit - 0.5 * physics.timestep():
            trav.stop(tv.TIME_LIMIT, f"bar {self.n_bars - 1} not reached within {self._time_limit:g} s")

    def _free_hand(self, physics) -> tuple[np.ndarray, np.ndarray, int]:
        trav = self._trav
        assert trav is not None  # bound by get_observation or initialize_episode
        hand = trav.swinging_hand
        bar = trav.next_bar
        h = trav.hands[hand]
        return trav.bars_xz[bar] - h.tip_position(), trav.tip_velocity(hand), bar

    def get_observation(self, physics: LadderPhysics) -> collections.OrderedDict:
        """The observation: the angles as sines and cosines, the rates (rad/s), hand 1's slides
        (m, m/s) and the free hand's vector and velocity to its next bar (module docstring)."""
        trav = self._bind(physics)  # the spec may be asked before the first reset
        q = physics.angles()
        root, root_v = physics.root()
        to_bar, v, bar = self._free_hand(physics)
        obs = collections.OrderedDict()
        obs["orientations"] = np.concatenate((np.sin(q), np.cos(q)))
        obs["velocity"] = physics.velocities()
        obs["root_position"] = root
        obs["root_velocity"] = root_v
        obs["holding"] = np.array([float(trav.held[1] is not None), float(trav.held[2] is not None)])
        obs["held_bars"] = np.array([-1.0 if (b := trav.held[h]) is None else float(b) for h in (1, 2)])
        obs["hand_to_next_bar"] = to_bar
        obs["hand_velocity"] = v
        obs["next_gap"] = np.array(trav.gap(bar))
        obs["bars_reached"] = np.array([float(trav.bars_reached)])
        obs["time_remaining"] = np.array([self._time_limit - physics.time()])
        return obs

    def get_reward(self, physics: LadderPhysics) -> float:
        """1 at the step of a new grasp, else :data:`SHAPING_WEIGHT` times a Gaussian of the free
        hand's distance to its next bar."""
        if self._new_grasp:
            return 1.0
        to_bar, _, _ = self._free_hand(physics)
        distance = math.sqrt(float(to_bar.dot(to_bar)))
        return SHAPING_WEIGHT * gaussian_reward(distance, self._reward_margin)

    def get_termination(self, physics: LadderPhysics) -> float | None:
        """0 (a terminal step, no bootstrap) once the traversal has ended other than by the time
        limit, else None."""
        trav = self._trav
        if trav is not None and trav.phase == tv.DONE and trav.status != tv.TIME_LIMIT:
            return 0.0
        return None


__all__ = [
    "HEIGHT_RANGE",
    "LadderOptions",
    "LadderTask",
    "SHAPING_WEIGHT",
    "SPACING_RANGE",
    "irregular_ladder",
    "ladder",
    "ladder_irregular",
    "regular_ladder",
]
