"""The swing_grasp tasks: swing link 2's hand from bar_rear to bar_target and grasp it.

The robot starts in the paper's initial posture (link 1 on bar_pivot, link 2's hand on
bar_rear, at rest) and has ``time_limit`` seconds (1.5 by default) to put link 2's hand on
bar_target. Actions are the fraction of the 24 V supply applied to each dcmotor, in the
order (shoulder2_motor, shoulder1_motor) = (U2, U3); values outside [-1, 1] are clipped.

Link 2's hand follows the hand rule of :mod:`brachiation_mj.mjcf.hands` through
``physics.hand2`` (:class:`brachiation_mj.sim.hands.Hand`), as the verification does. The
episode starts just after the hand let go of bar_rear: it is open (hook2 and
arm2_collision make no contact) until it has released the bar, the first step at which
hook2_tip is ``HAND2.release_distance_m`` (3 cm) from bar_rear's axis with neither geom
touching it; then it closes, and touching bar_rear again fails the episode.

A grasp is read from MuJoCo's contact list, not from distances alone: hook2 (the hand's
finger) must touch bar_target while hook2_tip is within ``capture_radius`` of the bar's axis
and moves slower than ``max_grasp_speed``. The robot's collision geoms carry a contact
gap of :data:`TOUCH_TOLERANCE` (margin 0), so MuJoCo 4 lists a contact (``exclude`` = 1,
inactive) as soon as a geom is that close to a bar, while the contact exerts force only on
penetration: the dynamics are those of the plain model. On a grasp link 2's hand grasps
bar_target (a connect equality holds hook2_tip on the bar's axis) and the episode ends with
discount 0, as it does when hook2 touches the wrong bar, when any other part touches a bar,
or when the physics diverges. At the time limit the episode ends (discount 1) without
success. The outcome is :attr:`SwingGrasp.outcome`.

**Attempts** (``max_attempts``, 1 by default). A swing that misses turns back: the task counts
attempts on link 1's angle theta1 about bar_pivot (:class:`AttemptCounter`, a Schmitt trigger):
attempt 1 starts at the reset; an attempt has missed when theta1 has fallen
:data:`MISS_SWING_RAD` below its largest value in the attempt (the swing turned back), and the
next attempt starts when theta1 has risen that much above its least value since (the robot
swings forward again). :attr:`Outcome.attempt` is the attempt the episode ended in. With
``max_attempts`` > 1 the episode ends (status ``missed``, discount 0) when its
``max_attempts``-th attempt has missed; a longer ``time_limit`` (e.g. 5 s) leaves time for
them. With ``max_attempts`` = 1 the attempts are counted but never end the episode: the task
is the single-swing task, step for step. The grasp test is the same in every attempt.

**Randomization** (``task_kwargs={"randomize": "realistic"}``, a
:class:`~brachiation_mj.sim.scenario.Scenario`, or None): at each reset the model fields of
the previous episode are restored exactly, a draw seed is taken from the task's RandomState
(``self.random``, so the same ``random`` seed gives the same episodes) and the scenario's draw
for it is applied to the physics' model (:func:`brachiation_mj.sim.scenario.apply`); the
scenario's start level replaces ``angle_noise``/``velocity_noise``. The policy sees the
robot through the scenario's encoders (``orientations`` from the quantized angles,
``velocity`` the filtered differences of the readings, ``hand_to_target``/``hand_velocity``
from the read angles through the kinematics) and its actions reach the motors through the
delay FIFO (:class:`brachiation_mj.sim.sensing.DelayLine`). The episode's draw is
:attr:`SwingGrasp.draw`; :meth:`SwingGrasp.restore_model` puts the nominal model back.

**Another robot** (``task_kwargs={"params": PARAMS}``: a
:class:`~brachiation_mj.sysid.plant.Plant`, a parameter file's path or a RobotParams; None, the
default, is the paper's robot): the model is built from its robot and its two motors
(:meth:`Plant.spec <brachiation_mj.sysid.plant.Plant.spec>`), the bars placed for its l1, and
its sensing delay is added to the scenario's in the delay FIFO.

It is over 500 lines because it is one concept, the swing-and-grasp task as dm_control defines
a task: its options and factories, its outcome, and the episode hooks (the start, the sensing,
the contact-based grasp and its attempts, the reward), which share the task's state.
"""

from __future__ import annotations

import collections
import dataclasses
from typing import Any, NamedTuple

import mujoco
import numpy as np
from dm_control.rl import control
from dm_control.suite import base
from dm_control.utils import containers
from dm_env import specs

from brachiation_mj.checks import (
    check_environment_kwargs,
    check_int,
    check_nonnegative,
    check_positive,
    check_random,
)
from brachiation_mj.errors import ParameterError
from brachiation_mj.mjcf.conventions import ACTUATORS, COLLISION_GEOMS
from brachiation_mj.mjcf.hands import CAPTURE_RADIUS, HAND2, MAX_GRASP_SPEED, TOUCH_TOLERANCE, add_grasp
from brachiation_mj.mjcf.loader import make_spec
from brachiation_mj.planning.overrides import with_overrides
from brachiation_mj.robot import kinematics
from brachiation_mj.robot.hand_jacobian import hook2_jacobian
from brachiation_mj.robot.params import DT, INITIAL_POSTURE, PAPER_ROBOT, RobotParams
from brachiation_mj.sim import scenario as _scenario
from brachiation_mj.sim.scenario import ANGLE_NOISE, VELOCITY_NOISE
from brachiation_mj.sim.sensing import DelayLine, Encoder
from brachiation_mj.suite.physics import Physics, apply_action
from brachiation_mj.suite.reward import gaussian_reward, reward_margin
from brachiation_mj.sysid.params_file import as_plant
from brachiation_mj.sysid.plant import Plant

#: The swing tasks' default episode length (s).
DEFAULT_TIME_LIMIT: float = 1.5
_CONTROL_TIMESTEP = DT  # s, one MuJoCo step per action

#: Time constant (s) of the grasp equality's constraint (critically damped): 2.5 DT, the
#: stiffest MuJoCo's RK4 at DT integrates stably; the hook then stays within a millimetre
#: of the bar's axis against both motors at full supply.
GRASP_TIMECONST: float = 0.005
#: The bars of the swing: the one to grasp, the one hand 2 starts on, the one hand 1 holds.
TARGET_BAR, REAR_BAR, PIVOT_BAR = "bar_target", "bar_rear", "bar_pivot"
_FINGER = HAND2.finger_geoms
_OPEN = HAND2.open_geoms
#: Penetration (m) of the exact initial posture from rounding in the MJCF (about 1e-7 m).
_PENETRATION_TOLERANCE = 1e-6

SUITE = containers.TaggedTasks()

#: Outcome statuses.
RUNNING = "running"
GRASPED = "grasped"
WRONG_BAR = "wrong_bar"
OTHER_PART = "other_part_on_bar"
DIVERGED = "diverged"
TIME_LIMIT = "time_limit"
MISSED = "missed"

#: How far (rad) theta1 must turn back from its extreme for :class:`AttemptCounter` to count
#: a turn of the swing: a tenth of the swing's 0.87 rad, above the hovering of a hand held at
#: the bar (the planned swing's theta1 rises monotonically).
MISS_SWING_RAD: float = 0.1


class AttemptCounter:
    """The swing's attempts from link 1's angle theta1 (rad), fed every control step: attempt
    1 until theta1 falls ``hysteresis`` below its largest value (a miss), then the back swing
    until it rises ``hysteresis`` above its least value (the next attempt starts)."""

    def __init__(self, hysteresis: float = MISS_SWING_RAD) -> None:
        self.hysteresis = check_positive("hysteresis", hysteresis)
        self.reset()

    def reset(self) -> None:
        """Start again at attempt 1, swinging forward, with no extreme seen."""
        self.attempt = 1
        self.misses = 0
        self.forward = True
        self._extreme: float | None = None

    def update(self, theta1: float) -> bool:
        """Feed theta1 (rad); True when this step declared a miss."""
        th = float(theta1)
        if self._extreme is None:
            self._extreme = th
            return False
        if self.forward:
            if th > self._extreme:
                self._extreme = th
            elif th < self._extreme - self.hysteresis:
                self.misses += 1
                self.forward = False
                self._extreme = th
                return True
        else:
            if th < self._extreme:
                self._extreme = th
            elif th > self._extreme + self.hysteresis:
                self.attempt += 1
                self.forward = True
                self._extreme = th
        return False


def get_model_and_assets(plant: Plant | None = None) -> tuple[str, dict[str, bytes]]:
    """The MJCF (as a string) and its assets: the project's model plus the grasp elements.

    Built from ``brachiation_mj.mjcf.loader.make_spec("dcmotor")`` (``plant``'s
    :meth:`~brachiation_mj.sysid.plant.Plant.spec` if given) with MjSpec: link 2's
    grasp of bar_target (``mjcf.hands.add_grasp``: a site on the bar's axis and an inactive
    connect equality between hook2_tip and it) and :data:`TOUCH_TOLERANCE` as the gap of the
    robot's collision geoms.
    """
    spec = make_spec("dcmotor") if plant is None else plant.spec()
    add_grasp(spec, HAND2, TARGET_BAR, GRASP_TIMECONST)
    for name in COLLISION_GEOMS:
        geom = spec.geom(name)
        geom.margin = 0.0
        geom.gap = TOUCH_TOLERANCE
    return spec.to_xml(), {}


def _environment(task: SwingGrasp, time_limit: float, environment_kwargs) -> control.Environment:
    kwargs = check_environment_kwargs(environment_kwargs)
    if "n_sub_steps" not in kwargs:
        kwargs.setdefault("control_timestep", _CONTROL_TIMESTEP)
    physics = Physics.from_xml_string(*get_model_and_assets(task.plant))
    env = control.Environment(physics, task, time_limit=time_limit, **kwargs)
    task.set_control_timestep(env.control_timestep())
    return env


@dataclasses.dataclass(frozen=True)
class GraspOptions:
    """The options of the swing tasks that start at the paper's posture exactly
    (``swing_grasp_exact``): the grasp test, the attempts and the robot simulated.

    ``capture_radius`` (m) and ``max_grasp_speed`` (m/s): the grasp test; ``randomize``: None,
    a scenario name (``realistic``, ``nominal``) or a Scenario drawn per episode;
    ``max_attempts``: swings allowed (an int >= 1); ``params``: the robot simulated (None: the
    paper's, a Plant, a parameter file's path or a RobotParams). Checked by :class:`SwingGrasp`."""

    capture_radius: float = CAPTURE_RADIUS
    max_grasp_speed: float = MAX_GRASP_SPEED
    randomize: object = None
    max_attempts: int = 1
    params: object = None


@dataclasses.dataclass(frozen=True)
class SwingTaskOptions(GraspOptions):
    """:class:`GraspOptions` and the start noise of ``swing_grasp``: uniform half-widths of the
    initial angles (rad) and velocities (rad/s)."""

    angle_noise: float = ANGLE_NOISE
    velocity_noise: float = VELOCITY_NOISE


@SUITE.add("benchmarking")
def swing_grasp(
    options: SwingTaskOptions | None = None,
    *,
    time_limit: float = DEFAULT_TIME_LIMIT,
    random=None,
    environment_kwargs=None,
    **overrides: Any,
) -> control.Environment:
    """Swing and grasp from a seeded, slightly perturbed initial posture; ``options``
    (:class:`SwingTaskOptions`, default its defaults) with the fields ``overrides`` names
    replaced (module docstring)."""
    task = SwingGrasp(with_overrides(SwingTaskOptions, options, overrides), time_limit=time_limit, random=random)
    return _environment(task, time_limit, environment_kwargs)


@SUITE.add("benchmarking")
def swing_grasp_exact(
    options: GraspOptions | None = None,
    *,
    time_limit: float = DEFAULT_TIME_LIMIT,
    random=None,
    environment_kwargs=None,
    **overrides: Any,
) -> control.Environment:
    """Swing and grasp from the paper's initial posture exactly, at rest (with ``randomize``,
    the scenario's start level perturbs it); ``options`` (:class:`GraspOptions`) with the
    fields ``overrides`` names replaced."""
    grasp = with_overrides(GraspOptions, options, overrides)
    fields = {f.name: getattr(grasp, f.name) for f in dataclasses.fields(GraspOptions)}
    task = SwingGrasp(
        SwingTaskOptions(**fields, angle_noise=0.0, velocity_noise=0.0), time_limit=time_limit, random=random
    )
    return _environment(task, time_limit, environment_kwargs)


class RejectedTouch(NamedTuple):
    """hook2 touching bar_target without a grasp: why, when, how far and how fast."""

    reason: str  # "outside_capture_radius" or "too_fast"
    time_s: float
    tip_distance_m: float  # hook2_tip to the bar's axis
    speed_mps: float  # hook2_tip's speed


@dataclasses.dataclass(frozen=True)
class Outcome:
    """How an episode ended. ``status`` is one of running, grasped, wrong_bar,
    other_part_on_bar, diverged, time_limit, missed; ``attempt``: the attempt it ended in."""

    status: str = RUNNING
    time_s: float | None = None
    bar: str | None = None
    part: str | None = None
    impact_speed_mps: float | None = None  # hook2_tip's speed at the end
    tip_distance_m: float | None = None  # hook2_tip to bar_target's axis at the end
    release_time_s: float | None = None  # when link 2's hand closed again
    rejected_touches: tuple[RejectedTouch, ...] = ()
    message: str = ""
    attempt: int = 1

    @property
    def grasped(self) -> bool:
        """Whether the episode ended in a grasp."""
        return self.status == GRASPED

    @property
    def done(self) -> bool:
        """Whether the episode has ended (its status is no longer running)."""
        return self.status != RUNNING


class SwingGrasp(base.Task):
    """Swing from bar_rear and grasp bar_target (see the module docstring)."""

    def __init__(
        self,
        options: SwingTaskOptions | None = None,
        time_limit: float = DEFAULT_TIME_LIMIT,
        random=None,
    ):
        """``options``: :class:`SwingTaskOptions` (default its defaults); time limit in s;
        ``random``: RandomState, seed or None."""
        opts = SwingTaskOptions() if options is None else options
        if not isinstance(opts, SwingTaskOptions):
            raise ParameterError(f"options must be a SwingTaskOptions, got {opts!r}")
        self.options = opts
        angle_noise, velocity_noise = opts.angle_noise, opts.velocity_noise
        capture_radius, max_grasp_speed = opts.capture_radius, opts.max_grasp_speed
        randomize, max_attempts, params = opts.randomize, opts.max_attempts, opts.params
        self._plant = None if params is None else as_plant(params, "params")
        if randomize is None or isinstance(randomize, _scenario.Scenario):
            self._scenario = randomize
        elif isinstance(randomize, str):
            self._scenario = _scenario.get(randomize)
        else:
            raise ParameterError(
                f"randomize must be None, a scenario name "
                f"({', '.join(_scenario.SCENARIOS)}) or a Scenario, got {randomize!r}"
            )
        if self._scenario is not None:
            angle_noise = self._scenario.angle_noise_rad
            velocity_noise = self._scenario.velocity_noise_radps
        self._saved_model: dict[str, np.ndarray] | None = None
        self._draw: _scenario.Draw | None = None
        self._draw_seed: int | None = None
        self._encoder: Encoder | None = None
        self._delay_line: DelayLine | None = None
        self._sensed: tuple[np.ndarray, np.ndarray] | None = None
        self.set_control_timestep(_CONTROL_TIMESTEP)
        self._angle_noise = check_nonnegative("angle_noise", angle_noise)
        self._velocity_noise = check_nonnegative("velocity_noise", velocity_noise)
        self._capture_radius = check_positive("capture_radius", capture_radius)
        self._max_grasp_speed = check_positive("max_grasp_speed", max_grasp_speed)
        self._time_limit = check_positive("time_limit", time_limit)
        self._max_attempts = check_int("max_attempts", max_attempts, low=1)
        self._attempts = AttemptCounter()
        self._reward_margin = reward_margin(self._robot)
        self._outcome = Outcome()
        self._released = False
        self._release_time: float | None = None
        self._rejected: list[RejectedTouch] = []
        self._in_reset = False
        self._arm2_rgba: np.ndarray | None = None
        super().__init__(random=check_random(random))

    @property
    def capture_radius(self) -> float:
        """m"""
        return self._capture_radius

    @property
    def max_grasp_speed(self) -> float:
        """m/s"""
        return self._max_grasp_speed

    @property
    def reward_margin(self) -> float:
        """m: the reward's Gaussian margin, twice the bar spacing (the reward is 0.1 there)."""
        return self._reward_margin

    def set_grasp_test(self, capture_radius: float, max_grasp_speed: float) -> None:
        """Change the grasp test from the next touch on: ``capture_radius`` (m) and
        ``max_grasp_speed`` (m/s), each > 0 (a curriculum on the grasp, as
        ``brachiation_mj.rl.curriculum.ToleranceCurriculum`` runs; ParameterError naming the value)."""
        self._capture_radius = check_positive("capture_radius", capture_radius)
        self._max_grasp_speed = check_positive("max_grasp_speed", max_grasp_speed)

    @property
    def time_limit(self) -> float:
        """s"""
        return self._time_limit

    @property
    def plant(self) -> Plant | None:
        """The robot simulated (None: the paper's, no delay)."""
        return self._plant

    @property
    def _robot(self) -> RobotParams:
        return PAPER_ROBOT if self._plant is None else self._plant.robot

    @property
    def max_attempts(self) -> int:
        """Swings allowed (1: the single-swing task)."""
        return self._max_attempts

    @property
    def attempt(self) -> int:
        """The current attempt (1-based)."""
        return self._attempts.attempt

    @property
    def randomize(self) -> _scenario.Scenario | None:
        """The scenario drawn per episode, or None."""
        return self._scenario

    @property
    def draw(self) -> _scenario.Draw | None:
        """This episode's model draw (None without ``randomize``)."""
        return self._draw

    @property
    def draw_seed(self) -> int | None:
        """The seed of this episode's draw (taken from ``self.random`` at the reset)."""
        return self._draw_seed

    def reseed(self, seed) -> None:
        """Start the task's RandomState again from ``seed``: the next reset is the first episode
        of ``suite.load(..., task_kwargs={"random": seed, ...})`` (an environment reused for
        many seeded episodes, as the robustness study does)."""
        self._random = np.random.RandomState(seed)

    def set_control_timestep(self, dt: float) -> None:
        """The control step (s) the encoders' differences and the delay FIFO count in (the
        suite's factories set it from the environment)."""
        dt = check_positive("control_timestep", dt)
        self._control_dt = dt
        sc = self._scenario
        self._encoder = Encoder(sc.encoder, dt) if sc is not None and sc.encoder else None
        delay = (sc.delay if sc is not None else 0.0) + (self._plant.delay if self._plant is not None else 0.0)
        self._delay_line = DelayLine(delay, dt) if delay else None

    def restore_model(self, physics: Physics) -> None:
        """Undo this episode's draw: the model's fields back to their nominal bytes."""
        if self._saved_model is not None:
            _scenario.restore(physics.model.ptr, self._saved_model)
            self._saved_model = None
            self._draw = None

    @property
    def status(self) -> str:
        """The current episode's status: ``running`` until it ends, then its outcome's."""
        return self._outcome.status

    @property
    def outcome(self) -> Outcome:
        """The current episode's outcome (status ``running``, with the release time and the
        rejected touches so far, until it ends)."""
        if self._outcome.done:
            return self._outcome
        return Outcome(
            release_time_s=self._release_time, rejected_touches=tuple(self._rejected), attempt=self._attempts.attempt
        )

    def action_spec(self, physics: Physics) -> specs.BoundedArray:
        """Two supply fractions in [-1, 1]: (shoulder2_motor, shoulder1_motor)."""
        n = len(ACTUATORS)
        return specs.BoundedArray(
            shape=(n,), dtype=float, minimum=np.full(n, -1.0), maximum=np.full(n, 1.0), name="\t".join(ACTUATORS)
        )

    def initialize_episode(self, physics: Physics) -> None:
        """Initial posture at rest, each angle and velocity perturbed uniformly.

        Perturbations that would put a robot geom more than 1 um inside a bar are drawn
        again (a released hand starts beside the bar, not in it); the draws come from
        ``self.random`` only. The check sees hand 2 closed, whatever the previous episode left
        it: the same seed gives the same start after any episode (an open hand's finger makes
        no contact, so which draws were accepted depended on whether the last episode got as
        far as the release).
        """
        if self._scenario is not None:
            self.restore_model(physics)
            self._draw_seed = int(self.random.randint(0, 2**31 - 1))
            self._draw = self._scenario.draw(self._draw_seed)
            self._saved_model = _scenario.apply(physics.model.ptr, self._draw)
            if self._encoder is not None:
                self._encoder.reset()
        if self._delay_line is not None:
            self._delay_line.reset()
        q0 = np.asarray(INITIAL_POSTURE)
        physics.hand2.close()  # the check's hand, every episode alike (docstring); opened below
        for _ in range(1000):
            q = q0 + self.random.uniform(-1.0, 1.0, 3) * self._angle_noise
            qd = self.random.uniform(-1.0, 1.0, 3) * self._velocity_noise
            physics.set_paper_state(q, qd)
            mujoco.mj_kinematics(physics.model.ptr, physics.data.ptr)
            mujoco.mj_collision(physics.model.ptr, physics.data.ptr)
            if all(c.distance_m >= -_PENETRATION_TOLERANCE for c in physics.bar_contacts()):
                break
        else:  # pragma: no cover - needs noise of several degrees
            raise ParameterError(
                f"no initial state without bar penetration in 1000 draws with angle_noise="
                f"{self._angle_noise!r} rad; use a smaller perturbation"
            )
        self._outcome = Outcome()
        self._released = False
        self._release_time = None
        self._rejected = []
        self._attempts.reset()
        physics.hand2.open()  # the hand has just let go of bar_rear
        self._in_reset = True
        try:
            super().initialize_episode(physics)
        finally:
            self._in_reset = False

    def before_step(self, action, physics: Physics) -> None:
        """Supply fractions -> armature volts; clipped to [-1, 1]; bad shape or NaN raise."""
        apply_action(action, physics, self._delay_line)

    def after_step(self, physics: Physics) -> None:
        """Detect a grasp, a miss or a failure after the physics step (:meth:`detect`), and
        colour the reward geoms when visualized (:meth:`show_reward`)."""
        self.detect(physics)
        self.show_reward(physics)

    def detect(self, physics: Physics) -> None:
        """Apply the hand rule and the grasp test to the state after one physics step: the
        episode ends in a grasp, a miss or a failure, or runs on. Nothing during the reset or
        once the episode has ended."""
        if not self._in_reset and not self._outcome.done:
            self._detect(physics)

    def show_reward(self, physics: Physics) -> None:
        """Tint link 2 by the current reward when the task was made with ``visualize_reward``."""
        if self._visualize_reward:
            self._set_reward_colors(physics)

    def _end(self, physics: Physics, status: str, message: str, **fields) -> None:
        self._outcome = Outcome(
            status=status,
            time_s=physics.time(),
            impact_speed_mps=physics.hand_speed(),
            tip_distance_m=physics.hand_distance_to_target(),
            release_time_s=self._release_time,
            rejected_touches=tuple(self._rejected),
            message=message,
            attempt=self._attempts.attempt,
            **fields,
        )

    def _detect(self, physics: Physics) -> None:
        t = physics.time()
        if physics.divergence is not None:
            self._end(physics, DIVERGED, physics.divergence)
            return
        hand = physics.hand2
        if not self._released and hand.released_from(REAR_BAR):
            self._released = True
            self._release_time = t
            hand.close()  # the hook closes again, ready to catch bar_target
        grasp = None
        for c in physics.bar_contacts():
            if c.bar == REAR_BAR and c.part in _OPEN and not self._released:
                continue  # link 2 still on the bar it starts from
            if c.part not in _FINGER:
                self._end(physics, OTHER_PART, f"{c.part} touched {c.bar} at t={t:.3f} s", part=c.part, bar=c.bar)
                return
            if c.bar == PIVOT_BAR or (c.bar == REAR_BAR and self._released):
                self._end(physics, WRONG_BAR, f"{c.part} touched {c.bar} at t={t:.3f} s", part=c.part, bar=c.bar)
                return
            if c.bar == TARGET_BAR:
                grasp = c
        if grasp is not None:
            distance = physics.hand_distance_to_target()
            speed = physics.hand_speed()
            if distance > self._capture_radius:
                self._rejected.append(RejectedTouch("outside_capture_radius", t, distance, speed))
            elif speed > self._max_grasp_speed:
                self._rejected.append(RejectedTouch("too_fast", t, distance, speed))
            else:
                self._end(
                    physics,
                    GRASPED,
                    f"{grasp.part} grasped {TARGET_BAR} at t={t:.3f} s",
                    part=grasp.part,
                    bar=TARGET_BAR,
                )
                physics.set_grasp(True)
                return
        if self._attempts.update(physics.angles()[0]) and self._attempts.misses >= self._max_attempts > 1:
            self._end(
                physics, MISSED, f"attempt {self._attempts.attempt} of {self._max_attempts} missed at t={t:.3f} s"
            )
            return
        if t >= self._time_limit - 0.5 * physics.timestep():
            self._end(physics, TIME_LIMIT, f"no grasp within {self._time_limit} s")

    def get_observation(self, physics: Physics) -> collections.OrderedDict:
        """sin/cos of (theta1, theta2, theta3), their velocities, hook2_tip -> target (x, z),
        hook2_tip's velocity (x, z), and the time remaining (s)."""
        obs = collections.OrderedDict()
        if self._encoder is None:
            q = physics.angles()
            obs["orientations"] = np.concatenate((np.sin(q), np.cos(q)))
            obs["velocity"] = physics.velocities()
            obs["hand_to_target"] = physics.hand_to_target()
            obs["hand_velocity"] = physics.hand_velocity()
        else:
            q_true = physics.angles()
            q, qd = self._encoder(physics.time(), q_true)
            # the task's robot; the offset of the read hand from the true one
            tip, tip_true = kinematics.hook2(q, self._robot), kinematics.hook2(q_true, self._robot)
            obs["orientations"] = np.concatenate((np.sin(q), np.cos(q)))
            obs["velocity"] = qd
            obs["hand_to_target"] = physics.hand_to_target() - (tip - tip_true)
            obs["hand_velocity"] = hook2_jacobian(q, self._robot) @ qd
        obs["time_remaining"] = np.array([self._time_limit - physics.time()])
        return obs

    def get_reward(self, physics: Physics) -> float:
        """1 on the grasp; otherwise a Gaussian of hook2_tip's distance to the target axis
        (0.1 at twice the bar spacing, the hand's start)."""
        if self._outcome.status == GRASPED:
            return 1.0
        return gaussian_reward(physics.hand_distance_to_target(), self._reward_margin)

    def get_termination(self, physics: Physics) -> float | None:
        """0 (terminal) once the episode has an outcome other than the time limit."""
        if self._outcome.done and self._outcome.status != TIME_LIMIT:
            return 0.0
        return None

    def _set_reward_colors(self, physics: Physics) -> None:
        """Tint link 2 from its colour toward yellow as the reward rises (reward ** 4)."""
        rgba = physics.named.model.mat_rgba
        if self._arm2_rgba is None:
            self._arm2_rgba = np.array(rgba["arm2_mat"])
        blend = float(np.clip(self.get_reward(physics), 0.0, 1.0)) ** 4
        rgba["arm2_mat"] = blend * np.array([1.0, 0.85, 0.1, 1.0]) + (1.0 - blend) * self._arm2_rgba


__all__ = [
    "ANGLE_NOISE",
    "AttemptCounter",
    "CAPTURE_RADIUS",
    "DIVERGED",
    "GRASPED",
    "GRASP_TIMECONST",
    "GraspOptions",
    "MAX_GRASP_SPEED",
    "MISSED",
    "MISS_SWING_RAD",
    "OTHER_PART",
    "Outcome",
    "RUNNING",
    "RejectedTouch",
    "SUITE",
    "SwingGrasp",
    "SwingTaskOptions",
    "TIME_LIMIT",
    "TOUCH_TOLERANCE",
    "VELOCITY_NOISE",
    "WRONG_BAR",
    "get_model_and_assets",
    "swing_grasp",
    "swing_grasp_exact",
]
