"""Scenarios: what differs between the robot the controller was planned for and the real one.

A :class:`Scenario` holds one level per factor (0 = off):

============  ============================================================  ===========
factor        what is drawn per episode (uniform, from the episode's seed)  realistic
============  ============================================================  ===========
``mass``      each body's (arm1, joint_lump, torso, arm2) mass, COM            0.1
              distance along its link and inertia: factor 1 +- level
``motor``     each dcmotor's resistance and torque constant: 1 +- level         0.1
``friction``  the hook's viscous friction mu1 in [0, level] N m s               0.02
``start``     initial angles +- level[0] deg, rates +- level[1] deg/s           (1, 3)
              (the task's ``angle_noise``/``velocity_noise``)
``encoder``   counts per revolution at the joint (angles quantized,            2000
              velocities estimated from them)
``delay``     seconds from the sample to the voltage reaching the motor        0.005
============  ============================================================  ===========

The controller knows the nominal robot only. Model factors are applied to an ``MjModel``
(:func:`apply`) and undone exactly (:func:`restore`, every field byte-identical); on the free
(ladder) model the hook friction is the numeric ``hook_mu1`` that each hand's hook tendon takes
at its grasp (:class:`brachiation_mj.sim.hands.Hand`: apply before making the hands); sensing and
delay live on the policy side (:class:`brachiation_mj.sim.sensing.SensedPolicy`); the start
factor goes to the task (:meth:`Scenario.task_kwargs`).

With the torque constant scaled, the drive's current limit stays the nominal stall current
(the drive limits current, not torque), so the dcmotor's force limit scales with Kt too;
``body_subtreemass`` and the other ``mj_setConst`` quantities are left at their nominal values
(they set constraint softness, not the dynamics of the swing).
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from brachiation_mj.checks import check_nonnegative, check_seed
from brachiation_mj.errors import ParameterError
from brachiation_mj.mjcf import conventions
from brachiation_mj.mjcf.free import MU1_NUMERIC

#: The four bodies of the robot whose inertial parameters vary.
BODIES: tuple[str, ...] = ("arm1", "joint_lump", "torso", "arm2")
#: Factor names, in the order of the table above.
FACTORS: tuple[str, ...] = ("mass", "motor", "friction", "start", "encoder", "delay")
#: Hook joint whose viscous friction (MuJoCo damping) is mu1.
HOOK_JOINT = "hook_pivot"

#: The task's start noise without a scenario: each initial angle perturbed uniformly by +- this
#: (rad, 1 deg), each initial angular velocity by +- :data:`VELOCITY_NOISE` (rad/s, 3 deg/s).
ANGLE_NOISE: float = math.radians(1.0)
VELOCITY_NOISE: float = math.radians(3.0)

#: The fields :func:`apply` writes (and :func:`restore` puts back).
_FIELDS: tuple[str, ...] = (
    "body_mass",
    "body_ipos",
    "body_inertia",
    "actuator_gainprm",
    "actuator_forcerange",
    "dof_damping",
    "numeric_data",
)


@dataclasses.dataclass(frozen=True)
class Scenario:
    """Levels of each factor (0 = off); see the module docstring for their meaning and units.
    ``start`` is (deg, deg/s); ``encoder`` counts per revolution; ``delay`` in s."""

    mass: float = 0.0
    motor: float = 0.0
    friction: float = 0.0
    start: tuple[float, float] = (0.0, 0.0)
    encoder: int = 0
    delay: float = 0.0

    def __post_init__(self) -> None:
        for name in ("mass", "motor"):
            value = check_nonnegative(name, getattr(self, name))
            if value >= 1.0:
                raise ParameterError(f"{name} level must be in [0, 1), got {value!r}")
            object.__setattr__(self, name, value)
        object.__setattr__(self, "friction", check_nonnegative("friction", self.friction))
        object.__setattr__(self, "delay", check_nonnegative("delay", self.delay))
        start = self.start
        if (isinstance(start, (int, float)) and not isinstance(start, bool)) and start == 0:
            start = (0.0, 0.0)
        try:
            a, v = start
        except (TypeError, ValueError) as exc:
            raise ParameterError(f"start must be (deg, deg/s), got {self.start!r}") from exc
        object.__setattr__(
            self, "start", (check_nonnegative("start angle (deg)", a), check_nonnegative("start rate (deg/s)", v))
        )
        enc = self.encoder
        if isinstance(enc, (bool, np.bool_)) or not isinstance(enc, (int, np.integer)) or enc < 0:
            raise ParameterError(f"encoder must be an integer >= 0 (counts per revolution), got {enc!r}")
        object.__setattr__(self, "encoder", int(enc))

    @property
    def angle_noise_rad(self) -> float:
        """The start's angle noise level in rad (``start[0]`` is in degrees)."""
        return math.radians(self.start[0])

    @property
    def velocity_noise_radps(self) -> float:
        """The start's rate noise level in rad/s (``start[1]`` is in deg/s)."""
        return math.radians(self.start[1])

    def task_kwargs(self, seed: int) -> dict:
        """``task_kwargs`` for ``suite.load('brachiation', 'swing_grasp', ...)``."""
        return {
            "random": check_seed("seed", seed),
            "angle_noise": self.angle_noise_rad,
            "velocity_noise": self.velocity_noise_radps,
        }

    def scaled(self, factor: float) -> Scenario:
        """Every level times ``factor`` (encoder counts divided by it: coarser)."""
        f = check_nonnegative("factor", factor)
        enc = 0 if self.encoder == 0 or f == 0 else max(1, int(round(self.encoder / f)))
        return Scenario(
            self.mass * f,
            self.motor * f,
            self.friction * f,
            (self.start[0] * f, self.start[1] * f),
            enc,
            self.delay * f,
        )

    def only(self, factor: str) -> Scenario:
        """This scenario with every factor but ``factor`` off."""
        if factor not in FACTORS:
            raise ParameterError(f"unknown scenario factor {factor!r}; valid: {', '.join(FACTORS)}")
        return dataclasses.replace(NOMINAL, **{factor: getattr(self, factor)})

    def draw(self, seed: int) -> Draw:
        """The model factors of one episode, drawn from ``seed`` alone."""
        rng = np.random.default_rng(check_seed("seed", seed))
        # always draw every number, so that one factor's draws do not depend on another's level
        u_body = rng.uniform(-1.0, 1.0, (len(BODIES), 3))
        u_motor = rng.uniform(-1.0, 1.0, (len(conventions.ACTUATORS), 2))
        u_fric = rng.uniform(0.0, 1.0)
        return Draw(
            body_factors=1.0 + self.mass * u_body,
            motor_factors=1.0 + self.motor * u_motor,
            mu1=None if self.friction == 0 else float(self.friction * u_fric),
        )


NOMINAL = Scenario()
REALISTIC = Scenario(mass=0.1, motor=0.1, friction=0.02, start=(1.0, 3.0), encoder=2000, delay=0.005)
SCENARIOS: dict[str, Scenario] = {"nominal": NOMINAL, "realistic": REALISTIC}


def get(name: str) -> Scenario:
    """A named scenario (``nominal``, ``realistic``)."""
    if name not in SCENARIOS:
        raise ParameterError(f"unknown scenario {name!r}; valid: {', '.join(SCENARIOS)}")
    return SCENARIOS[name]


@dataclasses.dataclass(frozen=True)
class Draw:
    """One episode's model factors: ``body_factors`` (4, 3) = (mass, COM distance, inertia) per
    body of :data:`BODIES`; ``motor_factors`` (2, 2) = (resistance, torque constant) per
    actuator; ``mu1`` the hook friction (N m s), None = the model's own."""

    body_factors: np.ndarray
    motor_factors: np.ndarray
    mu1: float | None


def levels_dict(s: Scenario) -> dict:
    """A scenario's levels as JSON, with units in the names."""
    return {
        "mass": s.mass,
        "motor": s.motor,
        "friction_nms": s.friction,
        "start_angle_deg": s.start[0],
        "start_velocity_degps": s.start[1],
        "encoder_counts": s.encoder,
        "delay_s": s.delay,
    }


def draw_dict(d: Draw | None) -> dict | None:
    """An episode's draw as JSON: per body (mass, COM distance, inertia) and per motor
    (resistance, torque constant) factors, the hook friction (N m s; None: the model's own)."""
    if d is None:
        return None
    return {
        "bodies": list(BODIES),
        "body_factor_columns": ["mass", "com", "inertia"],
        "body_factors": d.body_factors.tolist(),
        "motors": list(conventions.ACTUATORS),
        "motor_factor_columns": ["resistance", "torque_constant"],
        "motor_factors": d.motor_factors.tolist(),
        "mu1_nms": d.mu1,
    }


def apply(model: mujoco.MjModel, draw: Draw) -> dict[str, np.ndarray]:
    """Write ``draw`` into ``model``; returns what :func:`restore` needs to undo it."""
    saved = {name: np.array(getattr(model, name), copy=True) for name in _FIELDS}
    for i, name in enumerate(BODIES):
        b = model.body(name).id
        fm, fc, fi = draw.body_factors[i]
        model.body_mass[b] *= fm
        model.body_ipos[b] *= fc
        model.body_inertia[b] *= fi
    for i, name in enumerate(conventions.ACTUATORS):
        a = model.actuator(name).id
        fr, fk = draw.motor_factors[i]
        model.actuator_gainprm[a, 0] *= fr
        model.actuator_gainprm[a, 1] *= fk
        model.actuator_forcerange[a] *= fk
    if draw.mu1 is not None:
        mu1 = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, MU1_NUMERIC)
        if mu1 >= 0:  # the free (ladder) model: a hand's hook tendon takes mu1 from here at its grasp
            model.numeric_data[model.numeric_adr[mu1]] = draw.mu1
        else:
            model.dof_damping[model.joint(HOOK_JOINT).dofadr[0]] = draw.mu1
    return saved


def restore(model: mujoco.MjModel, saved: dict[str, np.ndarray]) -> None:
    """Undo :func:`apply` exactly."""
    for name, value in saved.items():
        getattr(model, name)[...] = value


__all__ = [
    "ANGLE_NOISE",
    "BODIES",
    "Draw",
    "FACTORS",
    "NOMINAL",
    "REALISTIC",
    "SCENARIOS",
    "Scenario",
    "VELOCITY_NOISE",
    "apply",
    "draw_dict",
    "get",
    "levels_dict",
    "restore",
]
