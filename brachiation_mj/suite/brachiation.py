"""Brachiation domain: swing link 2's hand from bar_rear to bar_target and grasp it.

The robot starts in the paper's initial posture (link 1 on bar_pivot, link 2's hand on
bar_rear, at rest) and has ``time_limit`` seconds (1.5 by default) to put link 2's hand on
bar_target. Actions are the fraction of the 24 V supply applied to each dcmotor, in the
order (shoulder2_motor, shoulder1_motor) = (U2, U3); values outside [-1, 1] are clipped.

A grasp is read from MuJoCo's contact list, not from distances alone: hook2 (the hand's
finger) must touch bar_target while hook2_tip is within ``capture_radius`` of the bar's axis
and moves slower than ``max_grasp_speed``. The robot's collision geoms carry a contact
gap of :data:`TOUCH_TOLERANCE` (margin 0), so MuJoCo 4 lists a contact (``exclude`` = 1,
inactive) as soon as a geom is that close to a bar, while the contact exerts force only on
penetration: the dynamics are those of the plain model. On a grasp the ``grasp`` connect equality is
activated (hook2_tip held on bar_target's axis) and the episode ends with discount 0, as it
does when hook2 touches the wrong bar, when any other part touches a bar, or when the
physics diverges. The episode starts just after link 2's hand let go of bar_rear: the hand is
open (hook2 and arm2_collision make no contact) until the release, the first step at which
hook2_tip is :data:`RELEASE_DISTANCE` from bar_rear's axis; then it closes, and touching
bar_rear again fails the episode. At the time limit the episode ends (discount 1)
without success. The outcome is :attr:`SwingGrasp.outcome`.
"""

from __future__ import annotations

import collections
import dataclasses
import math
from typing import NamedTuple

import mujoco
import numpy as np
from dm_control import mujoco as dm_mujoco
from dm_control.rl import control
from dm_control.suite import base
from dm_control.utils import containers, rewards
from dm_env import specs

from brachiation_mj import model as bm_model
from brachiation_mj.errors import ParameterError, StateError
from brachiation_mj.params import DT, HAND_RELEASE_DISTANCE, INITIAL_POSTURE, bar_spacing

_DEFAULT_TIME_LIMIT = 1.5  # s
_CONTROL_TIMESTEP = DT  # s, one MuJoCo step per action

#: Half-width of the uniform perturbation of each initial angle in swing_grasp (rad): 1 deg.
ANGLE_NOISE: float = math.radians(1.0)
#: Half-width of the uniform perturbation of each initial angular velocity (rad/s): 3 deg/s.
VELOCITY_NOISE: float = math.radians(3.0)
#: Largest distance (m) of hook2_tip from bar_target's axis at which a touch is a grasp:
#: half the bar radius, so the hook's throat (0.014 m beyond the tip) closes over the bar.
CAPTURE_RADIUS: float = 0.005
#: Largest speed (m/s) of hook2_tip at the touch for a grasp. The planned swing arrives at
#: rest; a hook meeting the bar faster than this would bounce off rather than settle.
MAX_GRASP_SPEED: float = 0.2
#: Contact gap (m) on the robot's collision geoms (margin 0): in MuJoCo 4 a geom this close
#: to a bar is listed in data.contact (touching) with no contact force until it penetrates.
#: Along link 2 the finger and the forearm's end are 34 mm apart and the bar between them
#: takes 32 mm (bar diameter plus the two capsule radii): 0.5 mm keeps "touching" distinct
#: from a hand passing 1 mm from the bar.
TOUCH_TOLERANCE: float = 0.0005

#: Distance (m) of hook2_tip from bar_rear's axis beyond which the hand has let go and closes
#: again (params.HAND_RELEASE_DISTANCE).
RELEASE_DISTANCE: float = HAND_RELEASE_DISTANCE

#: Robot collision geoms; hook2 is the reaching hand's finger.
ROBOT_GEOMS: tuple[str, ...] = ("hook1", "arm1_collision", "torso_collision", "arm2_collision", "hook2")
GRASP_EQUALITY = "grasp"
#: Time constant (s) of the grasp equality's constraint (critically damped): 2.5 DT, the
#: stiffest MuJoCo's RK4 at DT integrates stably; the hook then stays within a millimetre
#: of the bar's axis against both motors at full supply.
GRASP_TIMECONST: float = 0.005
GRASP_SITE = "bar_target_axis"
_HAND = "hook2"
#: Link 2's collision geoms: the hand and the forearm beside it start on bar_rear.
_LINK2 = ("hook2", "arm2_collision")
_TARGET, _REAR, _PIVOT = "bar_target", "bar_rear", "bar_pivot"
_STATE_SPEC = mujoco.mjtState.mjSTATE_INTEGRATION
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


def get_model_and_assets() -> tuple[str, dict[str, bytes]]:
    """The MJCF (as a string) and its assets: the project's model plus the grasp elements.

    Built from ``brachiation_mj.model.make_spec("dcmotor")`` with MjSpec: a site on
    bar_target's axis, an inactive connect equality ``grasp`` between hook2_tip and that
    site, and :data:`TOUCH_TOLERANCE` as the gap of the robot's collision geoms.
    """
    spec = bm_model.make_spec("dcmotor")
    spec.body(_TARGET).add_site(name=GRASP_SITE, pos=[0.0, 0.0, 0.0], size=[0.003, 0.0, 0.0])
    spec.add_equality(
        name=GRASP_EQUALITY,
        type=mujoco.mjtEq.mjEQ_CONNECT,
        objtype=mujoco.mjtObj.mjOBJ_SITE,
        name1="hook2_tip",
        name2=GRASP_SITE,
        active=False,
        solref=[GRASP_TIMECONST, 1.0],
    )
    for name in ROBOT_GEOMS:
        geom = spec.geom(name)
        geom.margin = 0.0
        geom.gap = TOUCH_TOLERANCE
    return spec.to_xml(), {}


def _environment(task: SwingGrasp, time_limit: float, environment_kwargs) -> control.Environment:
    kwargs = dict(environment_kwargs or {})
    if "n_sub_steps" not in kwargs:
        kwargs.setdefault("control_timestep", _CONTROL_TIMESTEP)
    physics = Physics.from_xml_string(*get_model_and_assets())
    return control.Environment(physics, task, time_limit=time_limit, **kwargs)


@SUITE.add("benchmarking")
def swing_grasp(
    time_limit: float = _DEFAULT_TIME_LIMIT,
    random=None,
    environment_kwargs=None,
    angle_noise: float = ANGLE_NOISE,
    velocity_noise: float = VELOCITY_NOISE,
    capture_radius: float = CAPTURE_RADIUS,
    max_grasp_speed: float = MAX_GRASP_SPEED,
) -> control.Environment:
    """Swing and grasp from a seeded, slightly perturbed initial posture."""
    task = SwingGrasp(angle_noise, velocity_noise, capture_radius, max_grasp_speed,
                      time_limit=time_limit, random=random)
    return _environment(task, time_limit, environment_kwargs)


@SUITE.add("benchmarking")
def swing_grasp_exact(
    time_limit: float = _DEFAULT_TIME_LIMIT,
    random=None,
    environment_kwargs=None,
    capture_radius: float = CAPTURE_RADIUS,
    max_grasp_speed: float = MAX_GRASP_SPEED,
) -> control.Environment:
    """Swing and grasp from the paper's initial posture exactly, at rest."""
    task = SwingGrasp(0.0, 0.0, capture_radius, max_grasp_speed,
                      time_limit=time_limit, random=random)
    return _environment(task, time_limit, environment_kwargs)


class BarContact(NamedTuple):
    """A robot collision geom touching a bar; ``distance`` (m) < 0 is penetration."""

    part: str
    bar: str
    distance: float


class Physics(dm_mujoco.Physics):
    """Physics of the brachiation robot with named accessors (paper order, SI units).

    A MuJoCo warning during :meth:`step` (a diverging simulation) does not raise: the state
    before the step is restored and :attr:`divergence` holds MuJoCo's message.
    """

    def _reload_from_data(self, data) -> None:
        super()._reload_from_data(data)
        m = self.model.ptr
        self._joint_ids = [m.joint(n).qposadr[0] for n in bm_model.JOINTS]
        self._dof_ids = [m.joint(n).dofadr[0] for n in bm_model.JOINTS]
        self._hand_site = m.site("hook2_tip").id
        self._target_body = m.body(_TARGET).id
        self._eq_grasp = m.equality(GRASP_EQUALITY).id
        self._geom_names = {m.geom(n).id: n for n in (*ROBOT_GEOMS, *bm_model.BARS)}
        self._bar_ids = np.array([m.geom(n).id for n in bm_model.BARS])
        self._saved_state = np.empty(mujoco.mj_stateSize(m, _STATE_SPEC))
        self._velocity = np.empty(6)
        self.divergence: str | None = None
        self._link2_collision = {m.geom(n).id: (int(m.geom_contype[m.geom(n).id]),
                                                int(m.geom_conaffinity[m.geom(n).id]))
                                 for n in _LINK2}

    def reset(self, keyframe_id=None) -> None:
        super().reset(keyframe_id)
        self.divergence = None

    def step(self, nstep: int = 1) -> None:
        m, d = self.model.ptr, self.data.ptr
        mujoco.mj_getState(m, d, self._saved_state, _STATE_SPEC)
        try:
            super().step(nstep)
        except control.PhysicsError as exc:
            self.divergence = str(exc)
            mujoco.mj_setState(m, d, self._saved_state, _STATE_SPEC)
            with self.suppress_physics_errors(), self.model.disable("actuation"):
                self.forward()

    def angles(self) -> np.ndarray:
        """Joint angles (theta1, theta2, theta3) in rad."""
        return self.data.qpos[self._joint_ids]

    def velocities(self) -> np.ndarray:
        """Joint angular velocities (theta1', theta2', theta3') in rad/s."""
        return self.data.qvel[self._dof_ids]

    def hand_position(self) -> np.ndarray:
        """hook2_tip's (x, z) in m."""
        return self.data.site_xpos[self._hand_site][[0, 2]]

    def hand_to_target(self) -> np.ndarray:
        """Vector (x, z) in m from hook2_tip to bar_target's axis (the bars run along y)."""
        return self.data.xpos[self._target_body][[0, 2]] - self.hand_position()

    def hand_to_bar(self, bar: str) -> np.ndarray:
        """Vector (x, z) in m from hook2_tip to the axis of ``bar``."""
        return self.named.data.xpos[bar][[0, 2]] - self.hand_position()

    def hand_velocity(self) -> np.ndarray:
        """hook2_tip's linear velocity (x, z) in m/s."""
        mujoco.mj_objectVelocity(self.model.ptr, self.data.ptr, mujoco.mjtObj.mjOBJ_SITE,
                                 self._hand_site, self._velocity, 0)
        return self._velocity[[3, 5]]

    def bar_contacts(self) -> tuple[BarContact, ...]:
        """Contacts between robot collision geoms and bars, from data.contact."""
        d = self.data.ptr
        if d.ncon == 0:
            return ()
        geoms = d.contact.geom
        dists = d.contact.dist
        out = []
        for (g1, g2), dist in zip(geoms, dists):
            if g1 in self._bar_ids:
                g1, g2 = g2, g1
            if g2 in self._bar_ids and g1 in self._geom_names:
                out.append(BarContact(self._geom_names[g1], self._geom_names[g2], float(dist)))
        return tuple(out)

    def grasp_active(self) -> bool:
        """Whether the grasp equality (hook2_tip held on bar_target) is active."""
        return bool(self.data.eq_active[self._eq_grasp])

    def set_grasp(self, active: bool) -> None:
        """Switch the grasp equality and recompute the state so the next step obeys it."""
        self.data.eq_active[self._eq_grasp] = bool(active)
        self.forward()

    def set_hand_open(self, open_: bool) -> None:
        """Open (True) or close link 2's hand. An open hand (hook2 and the forearm's end beside
        it) makes no contact with anything: the released hook lifting off bar_rear."""
        m = self.model.ptr
        for gid, (contype, conaffinity) in self._link2_collision.items():
            m.geom_contype[gid] = 0 if open_ else contype
            m.geom_conaffinity[gid] = 0 if open_ else conaffinity

    def hand_open(self) -> bool:
        """Whether link 2's hand is open (see :meth:`set_hand_open`)."""
        gid = next(iter(self._link2_collision))
        return bool(self.model.ptr.geom_contype[gid] == 0)

    def set_paper_state(self, q, qd=None) -> None:
        """Set joint angles and velocities from paper-order arrays (rad, rad/s)."""
        self.data.qpos[self._joint_ids] = q
        self.data.qvel[self._dof_ids] = 0.0 if qd is None else qd


class RejectedTouch(NamedTuple):
    """hook2 touching bar_target without a grasp: why, when, how far and how fast."""

    reason: str  # "outside_capture_radius" or "too_fast"
    time: float  # s
    tip_distance: float  # m, hook2_tip to the bar's axis
    speed: float  # m/s, hook2_tip's speed


@dataclasses.dataclass(frozen=True)
class Outcome:
    """How an episode ended. ``status`` is one of running, grasped, wrong_bar,
    other_part_on_bar, diverged, time_limit; times in s, distances in m, speeds in m/s."""

    status: str = RUNNING
    time: float | None = None
    bar: str | None = None
    part: str | None = None
    impact_speed: float | None = None
    tip_distance: float | None = None
    release_time: float | None = None
    rejected_touches: tuple[RejectedTouch, ...] = ()
    message: str = ""

    @property
    def grasped(self) -> bool:
        return self.status == GRASPED

    @property
    def done(self) -> bool:
        return self.status != RUNNING


def _check(name: str, value, positive: bool) -> float:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if not ok or value < 0 or (positive and value == 0):
        bound = "> 0" if positive else ">= 0"
        raise ParameterError(f"{name} must be a finite number {bound}, got {value!r}")
    return float(value)


class SwingGrasp(base.Task):
    """Swing from bar_rear and grasp bar_target (see the module docstring)."""

    def __init__(self, angle_noise: float = ANGLE_NOISE, velocity_noise: float = VELOCITY_NOISE,
                 capture_radius: float = CAPTURE_RADIUS, max_grasp_speed: float = MAX_GRASP_SPEED,
                 time_limit: float = _DEFAULT_TIME_LIMIT, random=None):
        """Angle noise in rad, velocity noise in rad/s (uniform half-widths), capture radius
        in m, grasp speed in m/s, time limit in s; ``random``: RandomState, seed or None."""
        self._angle_noise = _check("angle_noise", angle_noise, positive=False)
        self._velocity_noise = _check("velocity_noise", velocity_noise, positive=False)
        self._capture_radius = _check("capture_radius", capture_radius, positive=True)
        self._max_grasp_speed = _check("max_grasp_speed", max_grasp_speed, positive=True)
        self._time_limit = _check("time_limit", time_limit, positive=True)
        self._reward_margin = 2.0 * bar_spacing()
        self._outcome = Outcome()
        self._released = False
        self._release_time: float | None = None
        self._rejected: list[RejectedTouch] = []
        self._in_reset = False
        self._arm2_rgba: np.ndarray | None = None
        super().__init__(random=random)

    @property
    def capture_radius(self) -> float:
        return self._capture_radius

    @property
    def max_grasp_speed(self) -> float:
        return self._max_grasp_speed

    @property
    def time_limit(self) -> float:
        return self._time_limit

    @property
    def outcome(self) -> Outcome:
        """The current episode's outcome (status ``running``, with the release time and the
        rejected touches so far, until it ends)."""
        if self._outcome.done:
            return self._outcome
        return Outcome(release_time=self._release_time, rejected_touches=tuple(self._rejected))

    def action_spec(self, physics: Physics) -> specs.BoundedArray:
        """Two supply fractions in [-1, 1]: (shoulder2_motor, shoulder1_motor)."""
        n = len(bm_model.ACTUATORS)
        return specs.BoundedArray(shape=(n,), dtype=float, minimum=np.full(n, -1.0),
                                  maximum=np.full(n, 1.0), name="\t".join(bm_model.ACTUATORS))

    def initialize_episode(self, physics: Physics) -> None:
        """Initial posture at rest, each angle and velocity perturbed uniformly.

        Perturbations that would put a robot geom more than 1 um inside a bar are drawn
        again (a released hand starts beside the bar, not in it); the draws come from
        ``self.random`` only.
        """
        q0 = np.asarray(INITIAL_POSTURE)
        for _ in range(1000):
            q = q0 + self.random.uniform(-1.0, 1.0, 3) * self._angle_noise
            qd = self.random.uniform(-1.0, 1.0, 3) * self._velocity_noise
            physics.set_paper_state(q, qd)
            mujoco.mj_kinematics(physics.model.ptr, physics.data.ptr)
            mujoco.mj_collision(physics.model.ptr, physics.data.ptr)
            if all(c.distance >= -_PENETRATION_TOLERANCE for c in physics.bar_contacts()):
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
        physics.set_hand_open(True)  # the hand has just let go of bar_rear
        self._in_reset = True
        try:
            super().initialize_episode(physics)
        finally:
            self._in_reset = False

    def before_step(self, action, physics: Physics) -> None:
        """Supply fractions -> armature volts; clipped to [-1, 1]; bad shape or NaN raise."""
        action = getattr(action, "continuous_actions", action)
        try:
            a = np.asarray(action, dtype=float)
        except (TypeError, ValueError) as exc:
            raise StateError(f"action must be 2 numbers, got {action!r}") from exc
        if a.shape != (len(bm_model.ACTUATORS),):
            raise StateError(f"action must have shape (2,) (shoulder2_motor, shoulder1_motor), "
                             f"got shape {a.shape}: {action!r}")
        if not np.all(np.isfinite(a)):
            raise StateError(f"action must be finite, got {a.tolist()!r}")
        physics.set_control(np.clip(a, -1.0, 1.0) * physics.model.actuator_ctrlrange[:, 1])

    def after_step(self, physics: Physics) -> None:
        if not self._in_reset and not self._outcome.done:
            self._detect(physics)
        if self._visualize_reward:
            self._set_reward_colors(physics)

    def _end(self, physics: Physics, status: str, message: str, **fields) -> None:
        self._outcome = Outcome(
            status=status, time=float(physics.time()),
            impact_speed=float(np.linalg.norm(physics.hand_velocity())),
            tip_distance=float(np.linalg.norm(physics.hand_to_target())),
            release_time=self._release_time, rejected_touches=tuple(self._rejected),
            message=message, **fields,
        )

    def _detect(self, physics: Physics) -> None:
        t = float(physics.time())
        if physics.divergence is not None:
            self._end(physics, DIVERGED, physics.divergence)
            return
        contacts = physics.bar_contacts()
        if (not self._released
                and np.linalg.norm(physics.hand_to_bar(_REAR)) > RELEASE_DISTANCE
                and not any(c.part in _LINK2 and c.bar == _REAR for c in contacts)):
            self._released = True
            self._release_time = t
            physics.set_hand_open(False)  # the hook closes again, ready to catch bar_target
        grasp = None
        for c in contacts:
            if c.bar == _REAR and c.part in _LINK2 and not self._released:
                continue  # link 2 still on the bar it starts from
            if c.part != _HAND:
                self._end(physics, OTHER_PART, f"{c.part} touched {c.bar} at t={t:.3f} s",
                          part=c.part, bar=c.bar)
                return
            if c.bar == _PIVOT or (c.bar == _REAR and self._released):
                self._end(physics, WRONG_BAR, f"hook2 touched {c.bar} at t={t:.3f} s",
                          part=c.part, bar=c.bar)
                return
            if c.bar == _TARGET:
                grasp = c
        if grasp is not None:
            distance = float(np.linalg.norm(physics.hand_to_target()))
            speed = float(np.linalg.norm(physics.hand_velocity()))
            if distance > self._capture_radius:
                self._rejected.append(RejectedTouch("outside_capture_radius", t, distance, speed))
            elif speed > self._max_grasp_speed:
                self._rejected.append(RejectedTouch("too_fast", t, distance, speed))
            else:
                self._end(physics, GRASPED, f"hook2 grasped {_TARGET} at t={t:.3f} s",
                          part=_HAND, bar=_TARGET)
                physics.set_grasp(True)
                return
        if t >= self._time_limit - 0.5 * physics.timestep():
            self._end(physics, TIME_LIMIT, f"no grasp within {self._time_limit} s")

    def get_observation(self, physics: Physics) -> collections.OrderedDict:
        """sin/cos of (theta1, theta2, theta3), their velocities, hook2_tip -> target (x, z),
        hook2_tip's velocity (x, z), and the time remaining (s)."""
        q = physics.angles()
        obs = collections.OrderedDict()
        obs["orientations"] = np.concatenate([np.sin(q), np.cos(q)])
        obs["velocity"] = physics.velocities()
        obs["hand_to_target"] = physics.hand_to_target()
        obs["hand_velocity"] = physics.hand_velocity()
        obs["time_remaining"] = np.array([self._time_limit - physics.time()])
        return obs

    def get_reward(self, physics: Physics) -> float:
        """1 on the grasp; otherwise a Gaussian of hook2_tip's distance to the target axis
        (0.1 at twice the bar spacing, the hand's start)."""
        if self._outcome.grasped:
            return 1.0
        distance = float(np.linalg.norm(physics.hand_to_target()))
        return float(rewards.tolerance(distance, bounds=(0.0, 0.0), margin=self._reward_margin,
                                       sigmoid="gaussian", value_at_margin=0.1))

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
