"""The plant: one robot as identified, with its two motors and its sensing delay, and its model.

A :class:`Plant` is what a parameter file holds (:mod:`brachiation_mj.sysid.params_file`):
Table 2's :class:`~brachiation_mj.robot.params.RobotParams`, one
:class:`~brachiation_mj.robot.params.MotorParams` per actuator (U2 = ``shoulder2_motor``,
U3 = ``shoulder1_motor``: two real motors differ) and the delay (s) from an encoder sample to
the voltage reaching the motor.

Its physical parameters have names (:data:`PARAMETER_NAMES`): the robot's fields
(``m0`` .. ``mu3``), each motor's armature resistance and torque constant at the motor
(``R2``, ``Kt2``, ``R3``, ``Kt3``: ohm, N m/A) and ``delay``. A motor's (R, Kt) at its rated
voltage V are the catalogue numbers no-load speed V / Kt and stall torque V Kt / R
(:class:`MotorParams`'s own relations), so a plant built from names round-trips.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from brachiation_mj.checks import check_nonnegative
from brachiation_mj.errors import ParameterError
from brachiation_mj.mjcf.conventions import ACTUATORS
from brachiation_mj.mjcf.ladder import Ladder
from brachiation_mj.mjcf.ladder_model import ladder_model_copy, ladder_spec
from brachiation_mj.mjcf.loader import apply_motor, compile_spec, make_spec
from brachiation_mj.robot.params import PAPER_MOTOR, PAPER_ROBOT, ROBOT_FIELDS, MotorParams, RobotParams

#: Motor labels in the actuators' order (:data:`~brachiation_mj.mjcf.conventions.ACTUATORS`).
MOTOR_LABELS: tuple[str, str] = ("U2", "U3")
#: Named physical parameters of a plant.
MOTOR_PARAMETERS: tuple[str, ...] = ("R2", "Kt2", "R3", "Kt3")
PARAMETER_NAMES: tuple[str, ...] = ROBOT_FIELDS + MOTOR_PARAMETERS + ("delay",)
#: Parameter groups (the ``--params`` words of ``brachiation-mj identify``).
GROUPS: dict[str, tuple[str, ...]] = {
    "masses": ("m0", "m1", "m2", "m3"),
    "coms": ("a1", "a2", "a3"),
    "inertias": ("I1", "I2", "I3"),
    "friction": ("mu1",),
    "motor": MOTOR_PARAMETERS,
    "delay": ("delay",),
}
#: Units of each named parameter, for reports.
UNITS: dict[str, str] = {
    **{n: "kg" for n in ("m0", "m1", "m2", "m3")},
    **{n: "m" for n in ("l1", "l2", "l3", "a1", "a2", "a3")},
    **{n: "kg m^2" for n in ("I1", "I2", "I3")},
    **{n: "N m s/rad" for n in ("mu1", "mu2", "mu3")},
    "g": "m/s^2",
    "R2": "ohm",
    "R3": "ohm",
    "Kt2": "N m/A",
    "Kt3": "N m/A",
    "delay": "s",
}


def motor_from_constants(motor: MotorParams, resistance: float, torque_constant: float) -> MotorParams:
    """``motor`` with armature resistance R (ohm) and torque constant Kt (N m/A, motor side):
    no-load speed V / Kt and stall torque V Kt / R at its rated voltage V."""
    for name, value in (("resistance", resistance), ("torque_constant", torque_constant)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise ParameterError(f"motor {name} must be a finite number > 0, got {value!r}")
    v = motor.rated_voltage
    return motor.replace(no_load_speed_motor=v / torque_constant, stall_torque_motor=v * torque_constant / resistance)


@dataclasses.dataclass(frozen=True)
class Plant:
    """A robot, its motors (U2, U3) and its sensing delay (s). Defaults: the paper's, no delay."""

    robot: RobotParams = PAPER_ROBOT
    motors: tuple[MotorParams, MotorParams] = (PAPER_MOTOR, PAPER_MOTOR)
    delay: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.robot, RobotParams):
            raise ParameterError(f"robot must be a RobotParams, got {type(self.robot).__name__}")
        motors = tuple(self.motors)
        if len(motors) != 2 or not all(isinstance(m, MotorParams) for m in motors):
            raise ParameterError(f"motors must be two MotorParams (U2, U3), got {self.motors!r}")
        object.__setattr__(self, "motors", motors)
        object.__setattr__(self, "delay", check_nonnegative("delay", self.delay))

    @property
    def motor(self) -> MotorParams:
        """One motor for code that assumes two alike (planning, the controllers' envelope): the
        motors themselves if they are equal, else the envelope both can deliver (the smaller
        stall torque and the smaller no-load speed, at the first motor's rated voltage)."""
        a, b = self.motors
        if a == b:
            return a
        return a.replace(
            stall_torque_motor=min(a.stall_torque_motor, b.stall_torque_motor),
            no_load_speed_motor=min(a.no_load_speed_motor, b.no_load_speed_motor),
        )

    def value(self, name: str) -> float:
        """The named physical parameter (:data:`PARAMETER_NAMES`)."""
        check_names([name])
        if name in ROBOT_FIELDS:
            return float(getattr(self.robot, name))
        if name == "delay":
            return self.delay
        motor = self.motors[0 if name.endswith("2") else 1]
        return motor.resistance if name.startswith("R") else motor.torque_constant

    def values(self, names) -> dict[str, float]:
        """The values of the parameters ``names`` (SI units), by name."""
        return {n: self.value(n) for n in names}

    def with_values(self, values: dict[str, float]) -> Plant:
        """A copy with the named parameters set (validated by RobotParams and MotorParams)."""
        check_names(values)
        robot = self.robot.replace(**{k: float(v) for k, v in values.items() if k in ROBOT_FIELDS})
        motors = list(self.motors)
        for i, suffix in enumerate(("2", "3")):
            r, kt = values.get("R" + suffix), values.get("Kt" + suffix)
            if r is not None or kt is not None:
                m = motors[i]
                motors[i] = motor_from_constants(
                    m, float(m.resistance if r is None else r), float(m.torque_constant if kt is None else kt)
                )
        delay = float(values.get("delay", self.delay))
        return Plant(robot, (motors[0], motors[1]), delay)

    def spec(self, contacts: bool = True) -> mujoco.MjSpec:
        """The swing scene's spec for this robot and its two motors (``contacts=False``: the
        robot hanging free of the bars, as identification simulates it)."""
        spec = make_spec("dcmotor", self.robot, self.motors[0])
        if self.motors[1] != self.motors[0]:
            apply_motor(spec, self.motors[1], actuators=(ACTUATORS[1],))
        if not contacts:
            spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
        return spec

    def ladder_model(self, ladder: Ladder) -> mujoco.MjModel:
        """A fresh compiled model of this robot free on ``ladder``
        (:func:`~brachiation_mj.mjcf.ladder_model.ladder_model_copy` when the two motors are
        alike, else :func:`~brachiation_mj.mjcf.ladder_model.ladder_spec` with U3's motor
        written in)."""
        if self.motors[1] == self.motors[0]:
            return ladder_model_copy(ladder, self.robot, self.motors[0])
        spec = ladder_spec(ladder, self.robot, self.motors[0])
        apply_motor(spec, self.motors[1], actuators=(ACTUATORS[1],))
        return compile_spec(spec, "the plant's ladder model")

    def model(self, contacts: bool = True) -> mujoco.MjModel:
        """The compiled model of :meth:`spec`."""
        return compile_spec(self.spec(contacts), "the plant's model")


#: The bodies whose (mass, COM distance, inertia) a plant sets: (body, mass, a, I field names).
INERTIAL_BODIES: tuple[tuple[str, str, str, str], ...] = (
    ("arm1", "m1", "a1", "I1"),
    ("torso", "m3", "a3", "I3"),
    ("arm2", "m2", "a2", "I2"),
)
#: The joints whose viscous friction a plant sets, with their RobotParams field.
FRICTION_JOINTS: tuple[tuple[str, str], ...] = (("hook_pivot", "mu1"), ("shoulder2", "mu2"), ("shoulder1", "mu3"))


def write_plant(model: mujoco.MjModel, plant: Plant) -> mujoco.MjModel:
    """Write ``plant``'s masses, COM distances, inertias, frictions and motors into ``model`` (a
    compiled model of a robot with ``plant``'s lengths and gravity) in place, then recompute
    its derived constants (``mj_setConst``): the fields
    :func:`~brachiation_mj.mjcf.loader.apply_robot` and
    :func:`~brachiation_mj.mjcf.loader.apply_motor` set, without compiling (a few ms instead
    of tens). Returns ``model``."""
    robot = plant.robot
    for body, m, a, inertia in INERTIAL_BODIES:
        b = model.body(body)
        b.mass[0] = getattr(robot, m)
        b.ipos[:] = (0.0, 0.0, -getattr(robot, a))
        b.inertia[:2] = getattr(robot, inertia)
    model.body("joint_lump").mass[0] = robot.m0
    for joint, mu in FRICTION_JOINTS:
        model.dof_damping[model.joint(joint).dofadr[0]] = getattr(robot, mu)
    for name, motor in zip(ACTUATORS, plant.motors):
        act = model.actuator(name)
        act.gear[0] = motor.gear_ratio * motor.gear_efficiency
        act.gainprm[:2] = (motor.resistance, motor.torque_constant)
        act.ctrlrange[:] = (-motor.rated_voltage, motor.rated_voltage)
        act.forcerange[:] = (-motor.stall_torque_motor, motor.stall_torque_motor)
    mujoco.mj_setConst(model, mujoco.MjData(model))
    return model


def armature_currents(model: mujoco.MjModel, voltage, qvel) -> np.ndarray:
    """Armature currents (A) of the dcmotors (U2, U3) of ``model`` at ``voltage`` (..., 2) V and
    MuJoCo joint velocities ``qvel`` (..., nv): i = clip((v - Kt gear omega) / R, +-F / Kt), the
    dcmotor's own law with R, Kt (``gainprm``), gear and force limit F read from the model."""
    voltage = np.asarray(voltage, dtype=float)
    qvel = np.asarray(qvel, dtype=float)
    out = np.empty(voltage.shape)
    for j, name in enumerate(ACTUATORS):
        a = model.actuator(name).id
        dof = model.jnt_dofadr[model.actuator_trnid[a, 0]]
        r, kt = model.actuator_gainprm[a, 0], model.actuator_gainprm[a, 1]
        gear = model.actuator_gear[a, 0]
        limit = model.actuator_forcerange[a, 1] / kt
        out[..., j] = np.clip((voltage[..., j] - kt * gear * qvel[..., dof]) / r, -limit, limit)
    return out


def check_names(names) -> list[str]:
    """``names`` as a list if each is a plant parameter, else ParameterError naming it."""
    out = []
    for name in names:
        if name not in PARAMETER_NAMES:
            raise ParameterError(f"unknown parameter {name!r}; valid: {', '.join(PARAMETER_NAMES)}")
        out.append(name)
    return out


def expand_groups(spec: str) -> list[str]:
    """Parameter names from a comma list of groups (:data:`GROUPS`) and names, in
    :data:`PARAMETER_NAMES` order; ParameterError naming an unknown word."""
    words = [w.strip() for w in str(spec).split(",") if w.strip()]
    if not words:
        raise ParameterError(f"no parameters named in {spec!r}; groups: {', '.join(GROUPS)}")
    chosen: set[str] = set()
    for word in words:
        if word in GROUPS:
            chosen.update(GROUPS[word])
        elif word in PARAMETER_NAMES:
            chosen.add(word)
        else:
            raise ParameterError(
                f"unknown parameter or group {word!r}; groups: {', '.join(GROUPS)}; names: {', '.join(PARAMETER_NAMES)}"
            )
    return [n for n in PARAMETER_NAMES if n in chosen]


PAPER_PLANT = Plant()

__all__ = [
    "GROUPS",
    "MOTOR_LABELS",
    "MOTOR_PARAMETERS",
    "PAPER_PLANT",
    "PARAMETER_NAMES",
    "Plant",
    "UNITS",
    "armature_currents",
    "write_plant",
    "check_names",
    "expand_groups",
    "motor_from_constants",
]
