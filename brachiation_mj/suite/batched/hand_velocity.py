"""hook2_tip's world-frame linear velocity from position-stage fields, as MuJoCo sums it.

The task reads the hand's velocity with ``mj_objectVelocity`` after the velocity stage;
:class:`HandVelocity` computes the same bits from ``cdof``, ``qvel``, ``site_xpos`` and
``subtree_com`` (all known after the position stage), so that the batch can stop its step at
the position stage. :func:`hand_velocity_exact` checks, once a process, that it equals the batch
model's ``framelinvel`` sensor bit for bit; where it does not, the env reads the sensor.
"""

from __future__ import annotations

import mujoco
import numpy as np

from brachiation_mj.suite.batched.model import HAND_VELOCITY_SENSOR


class HandVelocity:
    """hook2_tip's world-frame linear velocity (x, z) in m/s from position-stage fields.

    The task reads it with ``mj_objectVelocity(site, flg_local=0)``, and the batch model's
    ``framelinvel`` sensor computes the same. Both need the velocity stage at the new state.
    Here the body velocity ``cvel`` of the hand's body is summed as ``mj_comVel`` sums it: the
    chain's dofs from the root out, ``cvel += cdof * qvel``, starting from the world's zeros.
    The site's velocity is then ``mju_transformSpatial`` to the site (the linear part minus
    (site - subtree_com of the root) x angular). The batch can then stop its step at the position
    stage: the velocity stage's passive and bias forces at the new state are never read, and
    skipping them saves about a tenth of a contact-free step.

    It is used only where it equals the sensor bit for bit (:func:`hand_velocity_exact`,
    checked on 2,000 random states once a process). The sums are plain IEEE products and sums,
    as MuJoCo's ``mju_addToScl`` does them here; a build of MuJoCo that fuses them (FMA) fails the
    check, and the env then reads the sensor after the full velocity stage. Only chains of
    hinge or slide joints, one per body, are handled (:attr:`valid`)."""

    def __init__(self, model: mujoco.MjModel, site: str = "hook2_tip"):
        #: The site's id, and the id of its chain's root body (whose subtree_com it reads).
        self.site = model.site(site).id
        body = int(model.site_bodyid[self.site])
        self.root = int(model.body_rootid[body])
        chain = []
        while body != 0:
            chain.append(body)
            body = int(model.body_parentid[body])
        dofs, self.valid = [], True
        for b in reversed(chain):  # root first: mj_comVel's forward pass
            n = int(model.body_dofnum[b])
            if n > 1:
                self.valid = False
            for k in range(n):
                dof = int(model.body_dofadr[b]) + k
                if int(model.jnt_type[model.dof_jntid[dof]]) not in (
                    int(mujoco.mjtJoint.mjJNT_HINGE),
                    int(mujoco.mjtJoint.mjJNT_SLIDE),
                ):
                    self.valid = False
                dofs.append(dof)
        #: The chain's dofs, root first (the order of the sums).
        self.dofs = np.array(dofs, dtype=np.int64)

    def compute(self, cdof: np.ndarray, qvel: np.ndarray, site_xpos: np.ndarray, subtree_com: np.ndarray) -> np.ndarray:
        """(n, 2): the site's velocity (x, z) from (n, nv, 6) ``cdof``, (n, nv) ``qvel``,
        (n, nsite, 3) ``site_xpos`` and (n, nbody, 3) ``subtree_com`` (the same operations, in
        the same order, as the kernel's ``hand_velocity``)."""
        n = len(qvel)
        ang, lin = np.zeros((n, 3)), np.zeros((n, 3))
        for dof in self.dofs.tolist():
            q = qvel[:, dof, None]
            ang = ang + cdof[:, dof, 0:3] * q
            lin = lin + cdof[:, dof, 3:6] * q
        dif = site_xpos[:, self.site] - subtree_com[:, self.root]
        cx = dif[:, 1] * ang[:, 2] - dif[:, 2] * ang[:, 1]
        cz = dif[:, 0] * ang[:, 1] - dif[:, 1] * ang[:, 0]
        return np.stack([lin[:, 0] - cx, lin[:, 2] - cz], axis=1)


_EXACT: bool | None = None  # hand_velocity_exact's answer, once a process


def hand_velocity_exact(model: mujoco.MjModel, n: int = 2000) -> bool:
    """Whether :class:`HandVelocity` equals the model's ``framelinvel`` sensor (which is
    ``mj_objectVelocity``) bit for bit on ``n`` random states (angles in [-6, 6] rad, speeds in
    [-30, 30] rad/s): checked once a process."""
    global _EXACT
    if _EXACT is None:
        hv = HandVelocity(model)
        if not hv.valid:
            _EXACT = False
            return False
        d = mujoco.MjData(model)
        rng = np.random.default_rng(12)
        adr = int(model.sensor(HAND_VELOCITY_SENSOR).adr[0])
        cdof, qvel = np.empty((n, model.nv, 6)), np.empty((n, model.nv))
        site, com = np.empty((n, model.nsite, 3)), np.empty((n, model.nbody, 3))
        want = np.empty((n, 2))
        for i in range(n):
            d.qpos[:] = rng.uniform(-6.0, 6.0, model.nq)
            d.qvel[:] = rng.uniform(-30.0, 30.0, model.nv)
            mujoco.mj_forward(model, d)
            cdof[i], qvel[i], site[i], com[i] = d.cdof, d.qvel, d.site_xpos, d.subtree_com
            want[i] = d.sensordata[adr], d.sensordata[adr + 2]
        _EXACT = bool(np.array_equal(hv.compute(cdof, qvel, site, com), want))
    return _EXACT


__all__ = ["HandVelocity", "hand_velocity_exact"]
