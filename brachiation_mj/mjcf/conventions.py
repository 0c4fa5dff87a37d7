"""Naming conventions of the MJCF model: element names, the paper's joint order, state helpers.

MuJoCo stores the hinges in chain order (hook_pivot, shoulder1, shoulder2) =
(theta1, theta3, theta2); :data:`PAPER_FROM_MJ` reorders to the paper's (theta1, theta2, theta3).
The actuators are ordered as the paper's torques: ctrl = (U2, U3).
"""

from __future__ import annotations

import mujoco
import numpy as np

from brachiation_mj.mjcf.ladder import BARS  # the swing scene's bars, rear to front

#: Joint names in the paper's order (theta1, theta2, theta3).
JOINTS: tuple[str, str, str] = ("hook_pivot", "shoulder2", "shoulder1")
#: Actuator names in the paper's torque order (U2, U3).
ACTUATORS: tuple[str, str] = ("shoulder2_motor", "shoulder1_motor")
#: The robot's collision geoms (they collide with the bars only); hook2 is link 2's finger.
COLLISION_GEOMS: tuple[str, ...] = ("hook1", "arm1_collision", "torso_collision", "arm2_collision", "hook2")
#: Index into a MuJoCo (qpos, qvel, qacc) vector for each paper coordinate.
PAPER_FROM_MJ: tuple[int, int, int] = (0, 2, 1)
#: The same permutation the other way (it is its own inverse).
MJ_FROM_PAPER: tuple[int, int, int] = (0, 2, 1)


def to_paper(x_mj) -> np.ndarray:
    """A MuJoCo (..., nv) joint vector in the paper's order (theta1, theta2, theta3)."""
    return np.asarray(x_mj)[..., list(PAPER_FROM_MJ)]


def to_mujoco(x_paper) -> np.ndarray:
    """A paper-order (..., 3) joint vector in MuJoCo's order (theta1, theta3, theta2)."""
    return np.asarray(x_paper)[..., list(MJ_FROM_PAPER)]


def set_state(model: mujoco.MjModel, data: mujoco.MjData, q, qd=None) -> None:
    """Set qpos/qvel from paper-order angles (rad) and velocities (rad/s), then mj_forward."""
    from brachiation_mj.robot.dynamics import as_state

    data.qpos[:] = to_mujoco(as_state("q", q))
    data.qvel[:] = 0.0 if qd is None else to_mujoco(as_state("qd", qd))
    mujoco.mj_forward(model, data)


def paper_mass_matrix(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """MuJoCo's dense mass matrix (``mj_fullM``) permuted to the paper's order."""
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    idx = list(PAPER_FROM_MJ)
    return full[np.ix_(idx, idx)]


def keyframe_posture(model: mujoco.MjModel, name: str) -> np.ndarray:
    """Paper-order angles of keyframe ``name`` (``initial`` or ``final``)."""
    key = model.key(name)
    return to_paper(np.array(key.qpos))


__all__ = [
    "ACTUATORS",
    "BARS",
    "COLLISION_GEOMS",
    "JOINTS",
    "MJ_FROM_PAPER",
    "PAPER_FROM_MJ",
    "keyframe_posture",
    "paper_mass_matrix",
    "set_state",
    "to_mujoco",
    "to_paper",
]
