"""The MJCF model: find it, load it, and build its variants with ``mujoco.MjSpec``.

``assets/brachiation.xml`` (the scene) includes ``assets/brachiation_robot.xml`` (the robot).
Variants are built from that one file, never from a second hand-written XML:

- ``"dcmotor"`` (default): the two shoulder joints driven by MuJoCo ``dcmotor`` actuators
  with Table 3's motor; the control is the armature voltage (V).
- ``"torque"``: ideal torque sources (``motor`` actuators, gear 1, no limits); the control is
  the joint torque (N m). Used by the cross-check and to replay planned torques.

Element names, the joint order and the state helpers are in
:mod:`brachiation_mj.mjcf.conventions`.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Literal

import mujoco
import numpy as np

from brachiation_mj.errors import ModelFileError, ParameterError
from brachiation_mj.mjcf.conventions import ACTUATORS
from brachiation_mj.mjcf.ladder import BARS, SWING_LADDER, Ladder, add_bars  # noqa: F401 (BARS: the swing scene's bars, re-exported)
from brachiation_mj.robot.params import PAPER_MOTOR, PAPER_ROBOT, MotorParams, RobotParams

SCENE_FILE = "brachiation.xml"
ROBOT_FILE = "brachiation_robot.xml"

Variant = Literal["dcmotor", "torque"]
VARIANTS: tuple[str, ...] = ("dcmotor", "torque")


def asset_dir() -> Path:
    """Folder holding the MJCF: inside the installed package, else the source tree's assets/."""
    packaged = resources.files("brachiation_mj") / "assets"
    if packaged.is_dir() and (packaged / SCENE_FILE).is_file():
        return Path(str(packaged))
    source = Path(__file__).resolve().parents[2] / "assets"
    if (source / SCENE_FILE).is_file():
        return source
    raise ModelFileError(f"cannot find {SCENE_FILE}: looked in {packaged} and {source}; reinstall brachiation_mj")


def scene_path() -> Path:
    """Path of the scene MJCF (without the bars, which :func:`make_spec` builds; open the whole
    scene with ``python -m brachiation_mj.mjcf.view``)."""
    return asset_dir() / SCENE_FILE


def load_spec(path: str | Path | None = None) -> mujoco.MjSpec:
    """Parse the scene (or the MJCF at ``path``) into an editable spec."""
    path = Path(path) if path is not None else scene_path()
    if not path.is_file():
        raise ModelFileError(f"model file not found: {path}")
    try:
        return mujoco.MjSpec.from_file(str(path))
    except Exception as exc:  # mujoco raises ValueError with the parser's message
        raise ModelFileError(f"cannot parse model file {path}: {exc}") from exc


def _require(kind: str, element, name: str):
    if element is None:
        raise ModelFileError(f"the model has no {kind} named {name!r}")
    return element


def _set_inertial(body, mass: float, com: float, inertia: float) -> None:
    body.mass = mass
    body.ipos = [0.0, 0.0, -com]
    old = np.asarray(body.inertia, dtype=float)
    body.inertia = [inertia, inertia, float(old[2]) if old[2] > 0 else 1e-5]
    body.explicitinertial = True


def _stretch_visuals(body, scale: float) -> None:
    """Scale a link's visual geoms (group 2, drawn for Table 2's lengths) along its axis (z)."""
    for geom in body.geoms:
        if geom.group != 2:
            continue
        ft = np.asarray(geom.fromto, dtype=float)
        if np.isfinite(ft[0]):
            geom.fromto = [ft[0], ft[1], ft[2] * scale, ft[3], ft[4], ft[5] * scale]
            continue
        pos = np.asarray(geom.pos, dtype=float)
        geom.pos = [pos[0], pos[1], pos[2] * scale]
        if geom.type == mujoco.mjtGeom.mjGEOM_BOX and np.allclose(geom.quat, [1, 0, 0, 0]):
            size = np.asarray(geom.size, dtype=float)
            geom.size = [size[0], size[1], size[2] * scale]


def apply_robot(spec: mujoco.MjSpec, robot: RobotParams) -> None:
    """Write ``robot``'s masses, COMs, inertias, lengths and frictions into ``spec``.

    The file's own numbers are Table 2's; this is for other robots (e.g. a mirrored view).
    Link geoms and sites follow the new lengths.
    """
    arm1 = _require("body", spec.body("arm1"), "arm1")
    lump = _require("body", spec.body("joint_lump"), "joint_lump")
    torso = _require("body", spec.body("torso"), "torso")
    arm2 = _require("body", spec.body("arm2"), "arm2")
    _set_inertial(arm1, robot.m1, robot.a1, robot.I1)
    _set_inertial(torso, robot.m3, robot.a3, robot.I3)
    _set_inertial(arm2, robot.m2, robot.a2, robot.I2)
    lump.mass = robot.m0
    lump.pos = [0.0, 0.0, -robot.l1]
    torso.pos = [0.0, 0.0, -robot.l1]
    spec.site("torso_tip").pos = [0.0, 0.0, -robot.l3]
    spec.site("hook2_tip").pos = [0.0, 0.0, -robot.l2]
    for body, length, paper in (
        (arm1, robot.l1, PAPER_ROBOT.l1),
        (torso, robot.l3, PAPER_ROBOT.l3),
        (arm2, robot.l2, PAPER_ROBOT.l2),
    ):
        _stretch_visuals(body, length / paper)
    geom = _require("geom", spec.geom("torso_collision"), "torso_collision")
    ft = list(geom.fromto)
    ft[5] = -robot.l3
    geom.fromto = ft
    arm1c = _require("geom", spec.geom("arm1_collision"), "arm1_collision")
    ft = list(arm1c.fromto)
    ft[5] = -robot.l1
    arm1c.fromto = ft
    arm2c = _require("geom", spec.geom("arm2_collision"), "arm2_collision")
    ft = list(arm2c.fromto)
    mouth = PAPER_ROBOT.l2 + ft[5]  # the hook's mouth: forearm end to hand tip, kept
    ft[5] = -(robot.l2 - mouth)
    arm2c.fromto = ft
    hook2 = _require("geom", spec.geom("hook2"), "hook2")
    ft = list(hook2.fromto)
    offset = ft[2] + PAPER_ROBOT.l2  # the finger's distance beyond the tip
    ft[2] = ft[5] = -robot.l2 + offset
    hook2.fromto = ft
    for jname, mu in (("hook_pivot", robot.mu1), ("shoulder2", robot.mu2), ("shoulder1", robot.mu3)):
        joint = _require("joint", spec.joint(jname), jname)
        damping = np.asarray(joint.damping, dtype=float).copy()
        damping[0] = mu
        joint.damping = damping
    spec.option.gravity = [0.0, 0.0, -robot.g]


def apply_motor(spec: mujoco.MjSpec, motor: MotorParams, actuators: tuple[str, ...] = ACTUATORS) -> None:
    """Write ``motor`` into the dcmotor ``actuators`` (default both: nominal parameters, gear,
    current limit)."""
    kt = motor.torque_constant
    for name in actuators:
        act = _require("actuator", spec.actuator(name), name)
        act.gear = [motor.gear_ratio * motor.gear_efficiency, 0, 0, 0, 0, 0]
        prm = np.zeros(10)
        prm[0] = motor.resistance
        prm[1] = kt
        act.gainprm = prm
        act.ctrlrange = [-motor.rated_voltage, motor.rated_voltage]
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-motor.stall_torque_motor, motor.stall_torque_motor]


def to_torque_variant(spec: mujoco.MjSpec) -> None:
    """Replace the dcmotors by ideal joint-torque sources (N m at the joint, unlimited)."""
    for name in ACTUATORS:
        act = _require("actuator", spec.actuator(name), name)
        act.set_to_motor()
        act.gear = [1.0, 0, 0, 0, 0, 0]
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_FALSE
        act.ctrlrange = [0.0, 0.0]
        act.forcerange = [0.0, 0.0]


def make_spec(
    variant: Variant = "dcmotor",
    robot: RobotParams = PAPER_ROBOT,
    motor: MotorParams = PAPER_MOTOR,
    path: str | Path | None = None,
    ladder: Ladder = SWING_LADDER,
) -> mujoco.MjSpec:
    """The scene as a spec, with ``robot`` and ``motor`` written in, as ``variant``.

    The bars are ``ladder``'s (:func:`~brachiation_mj.mjcf.ladder.add_bars`, placed for
    ``robot``: l1 sets the spacing), link 1 hangs from its pivot bar (no contact between them).
    """
    if variant not in VARIANTS:
        raise ParameterError(f"unknown model variant {variant!r}; valid: {', '.join(VARIANTS)}")
    if not isinstance(robot, RobotParams):
        raise ParameterError(f"robot must be a RobotParams, got {type(robot).__name__}")
    if not isinstance(motor, MotorParams):
        raise ParameterError(f"motor must be a MotorParams, got {type(motor).__name__}")
    if not isinstance(ladder, Ladder) or ladder.n_bars < 3:
        raise ParameterError(
            f"the scene's ladder must be a Ladder of >= 3 bars (a bar to leave, one to "
            f"hang from, one to reach), got {ladder!r}"
        )
    spec = load_spec(path)
    add_bars(spec, ladder, robot)
    spec.add_exclude(name="arm1_on_pivot", bodyname1="arm1", bodyname2=ladder.pivot_name)
    if robot != PAPER_ROBOT:
        apply_robot(spec, robot)
    if motor != PAPER_MOTOR:
        apply_motor(spec, motor)
    if variant == "torque":
        to_torque_variant(spec)
    return spec


def load_model(
    variant: Variant = "dcmotor",
    robot: RobotParams = PAPER_ROBOT,
    motor: MotorParams = PAPER_MOTOR,
    path: str | Path | None = None,
) -> mujoco.MjModel:
    """Compile the scene as ``variant`` with ``robot`` and ``motor``."""
    return compile_spec(make_spec(variant, robot, motor, path), "the model")


def compile_spec(spec: mujoco.MjSpec, what: str) -> mujoco.MjModel:
    """``spec`` compiled; ModelFileError ``cannot compile <what>: <MuJoCo's message>`` where
    MuJoCo refuses it."""
    try:
        return spec.compile()
    except Exception as exc:
        raise ModelFileError(f"cannot compile {what}: {exc}") from exc
