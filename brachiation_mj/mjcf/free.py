"""The robot free on a ladder: a model variant in which either hand can hold any bar.

Built with ``mujoco.MjSpec`` from the pinned scene (:func:`~brachiation_mj.mjcf.loader.make_spec`),
never from a second XML:

- **Root**: link 1 (arm1) at hand 1 with a slide along x (``root_x``), a slide along z
  (``root_z``), then the hinge ``hook_pivot`` about the bar axis (0, -1, 0), now link 1's
  absolute angle. qpos = (x, z, theta1, theta3, theta2): the three hinges keep the pinned
  model's meaning and order (:data:`HINGE_DOFS`). The slides measure hand 1 from the pivot bar.
- **Hands**: hand 1 gets a J hook like hand 2's (mouth toward +x, the direction of travel: the
  finger 14 mm from the tip, 45 deg from the link's axis toward body +x, which is where hand 2's
  finger lies when hand 2 holds, seen from the bar); ``hook1_tip`` and ``hook2_tip`` are the
  hands' tip sites. Each bar gets a site ``<bar>_axis`` on its axis.
- **Hands** are :mod:`brachiation_mj.mjcf.hands`'s :class:`~brachiation_mj.mjcf.hands.HandSpec`
  (:data:`HAND1`, :data:`HAND2`: tip sites, finger and forearm geoms, hook tendon, the hand
  rule's numbers), the one description the runtime :class:`brachiation_mj.sim.hands.Hand` also reads.
- **Holding**: one ``connect`` equality per (hand, bar) pair, named ``<hand>_on_<bar>``
  (``hand1_on_bar_pivot``; 2 x 22 = 44 for a 22-bar ladder), between the hand's tip site and
  the bar's axis site, inactive by default. :func:`hold` activates the pair, :func:`release`
  deactivates a hand's; an inactive equality costs nothing in the solver. With one hand
  holding, the robot is the paper's pinned three-link chain; with neither it falls.
- **Hook friction**: mu1 (N m s) acts on the holding link's absolute rotation as the damping of
  a fixed tendon: ``hand1_hook`` = theta1 (link 1's absolute angle), ``hand2_hook`` =
  theta1 + theta3 + theta2 (link 2's, all hinge axes (0, -1, 0)). Its passive force
  -mu1 d(angle)/dt reaches every hinge in the sum, which is the pinned model's -mu1 theta1'
  seen from either hand. :func:`hold` sets the holding hand's tendon damping to mu1, and
  :func:`release` to 0 (a model parameter: hold/release change ``model.tendon_damping``).
  The friction acts only while the hand holds a bar: a released hand, in flight, carries none.
  ``mj_resetData`` clears the equalities (``eq_active0`` is all off) but cannot reach the
  model's damping, so reset with :func:`reset` (``mj_resetData`` and then
  :func:`sync_hook_friction`, which sets each hand's damping from its equalities);
  :class:`brachiation_mj.suite.physics.Physics` does so on every reset.
- **Softness**: :data:`HOLD_SOLREF`, :data:`HOLD_SOLIMP`. MuJoCo's constraint impedance d is at
  most 0.9999; the soft constraint then leaves (1 - d)/d = 1e-4 of the unconstrained hand
  acceleration, a few 1e-4 relative in the joint accelerations (the cross-check measures it).
  The time constant 2 DT is the smallest MuJoCo allows without disabling its safety clamp.

Contacts are the pinned scene's (arm1 never touches the pivot bar it starts on).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from brachiation_mj.errors import ModelFileError, ParameterError
from brachiation_mj.mjcf import hands
from brachiation_mj.mjcf.hands import HandSpec, grasp_equality, grasp_site, hand_spec
from brachiation_mj.mjcf.ladder import SWING_LADDER, Ladder
from brachiation_mj.mjcf.loader import Variant, compile_spec, make_spec
from brachiation_mj.robot.params import DT, PAPER_MOTOR, PAPER_ROBOT, MotorParams, RobotParams

#: The hands: the hand rule's one description (:mod:`brachiation_mj.mjcf.hands`).
HAND1: HandSpec = hands.HAND1
HAND2: HandSpec = hands.HAND2
HANDS: tuple[HandSpec, HandSpec] = hands.HANDS
#: The hinges each hand's hook-friction tendon sums (link 1's, link 2's absolute angle).
_TENDON_JOINTS: dict[int, tuple[str, ...]] = {
    1: ("hook_pivot",),
    2: ("hook_pivot", "shoulder1", "shoulder2"),
}
ROOT_SLIDES: tuple[str, str] = ("root_x", "root_z")
#: Indices of (theta1, theta3, theta2) in the free model's qpos / qvel / qacc.
HINGE_DOFS: tuple[int, int, int] = (2, 3, 4)
#: The hold equality's solver parameters (see the module docstring).
HOLD_SOLREF: tuple[float, float] = (2.0 * DT, 1.0)
HOLD_SOLIMP: tuple[float, float, float, float, float] = (0.9999, 0.9999, 0.001, 0.5, 2.0)
#: Hand 1's J hook: the finger's distance from the tip (m) and its angle from the link's axis.
HOOK_REACH: float = 0.014
HOOK_ANGLE: float = math.radians(45.0)
#: Name prefix of hand 1's drawn hook (visual geoms only).
VISUAL_HOOK1_PREFIX = "hook1_visual"
#: Custom numeric holding the robot's mu1 (N m s) in the compiled model.
MU1_NUMERIC = "hook_mu1"


def axis_site(bar: str) -> str:
    """The site on ``bar``'s axis that a hand's connect equality holds (``hands.grasp_site``)."""
    return grasp_site(bar)


def equality_name(hand, bar: str) -> str:
    """The connect equality that holds ``hand`` (HandSpec or name) on ``bar``:
    ``<hand>_on_<bar>`` (``hands.grasp_equality``)."""
    return grasp_equality(hand, bar)


def _j_hook_hand1(spec: mujoco.MjSpec) -> None:
    fx = HOOK_REACH * math.sin(HOOK_ANGLE)
    fz = HOOK_REACH * math.cos(HOOK_ANGLE)
    finger = spec.geom("hook1")
    finger.fromto = [fx, -0.02, fz, fx, 0.02, fz]
    # the drawn hook (shank and arc, hook1_visual*): the pinned hand 1's curls toward -x;
    # mirrored in x it is hand 2's seen from the bar, its arc ending at the finger
    for geom in spec.geoms:
        if geom.name.startswith(VISUAL_HOOK1_PREFIX):
            ft = np.asarray(geom.fromto, dtype=float)
            geom.fromto = [-ft[0], ft[1], ft[2], -ft[3], ft[4], ft[5]]


def make_free_spec(
    variant: Variant = "dcmotor",
    robot: RobotParams = PAPER_ROBOT,
    motor: MotorParams = PAPER_MOTOR,
    ladder: Ladder = SWING_LADDER,
) -> mujoco.MjSpec:
    """The free model as a spec: the pinned scene on ``ladder``, the root freed (see above)."""
    spec = make_spec(variant, robot, motor, ladder=ladder)
    arm1 = spec.body("arm1")
    if arm1 is None or spec.joint("hook_pivot") is None:
        raise ModelFileError("the scene has no arm1 body with a hook_pivot joint")
    pivot = spec.joint("hook_pivot")
    mu1 = float(np.asarray(pivot.damping, dtype=float)[0])  # the robot's mu1 (apply_robot wrote it)
    spec.add_numeric(name=MU1_NUMERIC, data=[mu1])
    spec.delete(pivot)
    for name, axis in zip(ROOT_SLIDES, ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0])):
        arm1.add_joint(
            name=name, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis, damping=0.0, armature=0.0, frictionloss=0.0
        )
    arm1.add_joint(
        name="hook_pivot",
        type=mujoco.mjtJoint.mjJNT_HINGE,
        axis=[0.0, -1.0, 0.0],
        damping=0.0,
        armature=0.0,
        frictionloss=0.0,
    )
    _j_hook_hand1(spec)
    for hand in HANDS:
        tendon = spec.add_tendon(name=hand.hook_tendon, damping=0.0)
        for joint in _TENDON_JOINTS[hand.index]:
            tendon.wrap_joint(joint, 1.0)
    for bar in ladder.bar_names:
        spec.body(bar).add_site(name=axis_site(bar), pos=[0.0, 0.0, 0.0], size=[0.003, 0.0, 0.0])
        for hand in HANDS:
            spec.add_equality(
                name=equality_name(hand, bar),
                type=mujoco.mjtEq.mjEQ_CONNECT,
                objtype=mujoco.mjtObj.mjOBJ_SITE,
                name1=hand.tip_site,
                name2=axis_site(bar),
                active=False,
                solref=list(HOLD_SOLREF),
                solimp=list(HOLD_SOLIMP),
            )
    for key in spec.keys:  # the pinned keyframes: hand 1 on the pivot bar, slides at 0
        key.qpos = [0.0, 0.0, *np.asarray(key.qpos, dtype=float)]
    return spec


def load_free_model(
    variant: Variant = "dcmotor",
    robot: RobotParams = PAPER_ROBOT,
    motor: MotorParams = PAPER_MOTOR,
    ladder: Ladder = SWING_LADDER,
) -> mujoco.MjModel:
    """Compile :func:`make_free_spec`; no hand holds (:func:`hold` one)."""
    return compile_spec(make_free_spec(variant, robot, motor, ladder), "the free model")


def hold(model: mujoco.MjModel, data: mujoco.MjData, hand, bar: str, mu1: float | None = None) -> None:
    """Let ``hand`` (a HandSpec or its name) hold ``bar``: activate its connect equality and
    its hook friction (the runtime :class:`brachiation_mj.sim.hands.Hand` does the same).

    ``mu1`` (N m s) defaults to the robot's (:func:`hook_friction`). Only the equalities and
    the tendon damping change; call ``mj_forward`` (or step) afterwards.
    """
    spec = hand_spec(hand)
    try:
        eq = model.equality(equality_name(spec, bar)).id
    except KeyError as exc:
        raise ParameterError(f"the model has no bar {bar!r} for {spec.name} to hold") from exc
    release(model, data, spec)  # a hand holds one bar at a time
    data.eq_active[eq] = 1
    model.tendon_damping[model.tendon(spec.hook_tendon).id] = hook_friction(model) if mu1 is None else mu1


def release(model: mujoco.MjModel, data: mujoco.MjData, hand) -> None:
    """``hand`` (a HandSpec or its name) lets go of every bar; its hook friction stops."""
    spec = hand_spec(hand)
    prefix = equality_name(spec, "")
    for i in range(model.neq):
        if model.equality(i).name.startswith(prefix):
            data.eq_active[i] = 0
    model.tendon_damping[model.tendon(spec.hook_tendon).id] = 0.0


def holding(model: mujoco.MjModel, data: mujoco.MjData) -> dict[HandSpec, str | None]:
    """``{hand (HandSpec): bar held or None}``."""
    out: dict[HandSpec, str | None] = {h: None for h in HANDS}
    for i in range(model.neq):
        if data.eq_active[i]:
            name, _, bar = model.equality(i).name.partition("_on_")
            if name in hands.BY_NAME:
                out[hands.BY_NAME[name]] = bar
    return out


def sync_hook_friction(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Each hand's hook friction from ``data``'s equalities: mu1 (:func:`hook_friction`) on the
    tendon of a hand that holds a bar, 0 on a released hand's. A model without the hook
    tendons (the pinned scene) is left as it is."""
    held = holding(model, data)
    for spec in HANDS:
        tendon = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, spec.hook_tendon)
        if tendon >= 0:
            model.tendon_damping[tendon] = hook_friction(model) if held[spec] is not None else 0.0


def reset(model: mujoco.MjModel, data: mujoco.MjData, keyframe: str | None = None) -> None:
    """``mj_resetData`` (``mj_resetDataKeyframe`` for the named ``keyframe``), then
    :func:`sync_hook_friction`: no hand holds and no hook friction is left on."""
    if keyframe is None:
        mujoco.mj_resetData(model, data)
    else:
        try:
            key = model.key(keyframe).id
        except KeyError as exc:
            raise ParameterError(f"the model has no keyframe {keyframe!r}") from exc
        mujoco.mj_resetDataKeyframe(model, data, key)
    sync_hook_friction(model, data)


def hook_friction(model: mujoco.MjModel) -> float:
    """mu1 (N m s), the hook's viscous friction, as the model stores it (numeric ``hook_mu1``)."""
    return float(model.numeric(MU1_NUMERIC).data[0])


__all__ = [
    "HAND1",
    "HAND2",
    "HANDS",
    "HINGE_DOFS",
    "HOLD_SOLIMP",
    "HOLD_SOLREF",
    "axis_site",
    "equality_name",
    "hold",
    "holding",
    "hook_friction",
    "load_free_model",
    "make_free_spec",
    "release",
    "reset",
    "sync_hook_friction",
]
