"""A motion to render: MuJoCo qpos and joint torques on a time grid, from a trajectory or an
episode, and the poses (site points) the stick diagram needs at any time."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from brachiation_mj.errors import StateError
from brachiation_mj.mjcf.conventions import to_mujoco
from brachiation_mj.planning.trajectory import Trajectory
from brachiation_mj.render.scene import site_ids

#: Grid on which a trajectory is resampled (cubic Hermite) before linear interpolation (s).
RESAMPLE_DT = 0.001


@dataclass(frozen=True)
class Motion:
    """``t`` (K,) s increasing from 0; ``qpos`` (K, nq) in MuJoCo's order; ``torque`` (K, 2)
    (U2, U3) N m at the joints (NaN where unknown)."""

    t: np.ndarray
    qpos: np.ndarray
    torque: np.ndarray

    def __post_init__(self) -> None:
        t, qpos, torque = (np.asarray(a, dtype=float) for a in (self.t, self.qpos, self.torque))
        if t.ndim != 1 or t.size < 1:
            raise StateError(f"motion times must have shape (K,), K >= 1, got {t.shape}")
        if qpos.ndim != 2 or qpos.shape[0] != t.size:
            raise StateError(f"motion qpos must have shape ({t.size}, nq), got {qpos.shape}")
        if torque.shape != (t.size, 2):
            raise StateError(f"motion torque must have shape ({t.size}, 2), got {torque.shape}")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(qpos))):
            raise StateError("motion times or qpos are not finite")
        if t.size > 1 and not np.all(np.diff(t) > 0):
            raise StateError("motion times must increase strictly")
        object.__setattr__(self, "t", t - t[0])
        object.__setattr__(self, "qpos", qpos)
        object.__setattr__(self, "torque", torque)

    @property
    def duration(self) -> float:
        """The time of the last sample (s)."""
        return float(self.t[-1])

    @classmethod
    def from_trajectory(cls, traj: Trajectory, dt: float = RESAMPLE_DT) -> Motion:
        """The planned swing, resampled by :meth:`Trajectory.resampled` every ``dt`` s."""
        n = max(1, int(np.ceil(traj.T / dt - 1e-9)))
        fine = traj.resampled(np.linspace(0.0, traj.T, n + 1))
        return cls(fine.t, to_mujoco(fine.q), fine.u)

    def at(self, times) -> tuple[np.ndarray, np.ndarray]:
        """(qpos (n, nq), torque (n, 2)) linearly interpolated at ``times`` (clipped to the
        motion's span)."""
        times = np.clip(np.atleast_1d(np.asarray(times, dtype=float)), 0.0, self.duration)
        if self.t.size == 1:
            return (np.repeat(self.qpos, times.size, axis=0), np.repeat(self.torque, times.size, axis=0))
        qpos = np.stack([np.interp(times, self.t, c) for c in self.qpos.T], axis=-1)
        torque = np.stack([np.interp(times, self.t, c) for c in self.torque.T], axis=-1)
        return qpos, torque


class PoseSampler:
    """Site points (x, z) of hook1_tip, shoulder, hook2_tip, torso_tip from MuJoCo's own
    kinematics, so any model with those sites (e.g. the dm_control task's) is drawn right."""

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        self.data = mujoco.MjData(model)
        self.sites = site_ids(model)

    def points(self, qpos: np.ndarray) -> np.ndarray:
        """(n, 4, 2) for qpos (n, nq)."""
        qpos = np.atleast_2d(qpos)
        out = np.empty((qpos.shape[0], len(self.sites), 2))
        for k, q in enumerate(qpos):
            self.data.qpos[:] = q
            mujoco.mj_kinematics(self.model, self.data)
            out[k] = self.data.site_xpos[self.sites][:, [0, 2]]
        return out


def joint_torques(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """(U2, U3) N m the actuators apply at joints shoulder2 and shoulder1 (``qfrc_actuator``);
    NaN for a joint the model lacks."""
    out = np.full(2, np.nan)
    for k, name in enumerate(("shoulder2", "shoulder1")):
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if j >= 0:
            out[k] = data.qfrc_actuator[model.jnt_dofadr[j]]
    return out
