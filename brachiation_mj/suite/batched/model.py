"""The batched environment's model: the task's model for stepping, less what no step reads.

:func:`batch_model` is the MJCF of :func:`brachiation_mj.suite.swing.get_model_and_assets`
plus a world-frame linear-velocity sensor on hook2_tip (:data:`HAND_VELOCITY_SENSOR`), minus
the cameras, lights, unread sites, collision-free geoms and the energy computation: none of
them enters the dynamics or the observations, so the states it steps are the task's.
"""

from __future__ import annotations

import mujoco

from brachiation_mj.suite.swing import get_model_and_assets

#: The name of the batch model's ``framelinvel`` sensor on hook2_tip (world frame).
HAND_VELOCITY_SENSOR = "vector_hand_linvel"
#: The state the batch steps and the scratch Physics copies (MuJoCo's integration state).
STATE_SPEC = mujoco.mjtState.mjSTATE_INTEGRATION


def batch_model() -> mujoco.MjModel:
    """The task's model for stepping: plus a world-frame linear-velocity sensor on hook2_tip,
    minus what no step reads (cameras, lights, the sites other than hook2_tip and the grasp
    equality's -- the model has no sensor or tendon, and its actuators act on joints --, the
    geoms that collide with nothing -- the robot's bodies carry explicit inertials, so the
    dynamics are unchanged -- and the energy computation, which nothing reads)."""
    spec = mujoco.MjSpec.from_string(get_model_and_assets()[0])
    used = {"hook2_tip"} | {name for eq in spec.equalities for name in (eq.name1, eq.name2)}
    for element in (*spec.cameras, *spec.lights, *(s for s in spec.sites if s.name not in used)):
        spec.delete(element)
    for geom in list(spec.geoms):
        if geom.contype == 0 and geom.conaffinity == 0:
            spec.delete(geom)
    spec.add_sensor(
        name=HAND_VELOCITY_SENSOR,
        type=mujoco.mjtSensor.mjSENS_FRAMELINVEL,
        objtype=mujoco.mjtObj.mjOBJ_SITE,
        objname="hook2_tip",
    )
    model = spec.compile()
    model.opt.enableflags &= ~int(mujoco.mjtEnableBit.mjENBL_ENERGY)
    return model


__all__ = ["HAND_VELOCITY_SENSOR", "STATE_SPEC", "batch_model"]
