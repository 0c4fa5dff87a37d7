"""Which environments cannot touch a bar during their next steps: the contact-free bound.

:class:`ContactFreeSteps` bounds how far each robot collision geom can move in the next k
steps from the joint speeds and an assumed largest joint acceleration, and so which envs can
be stepped with MuJoCo's contact and constraint stages off (bit-identical in this model, and
cheaper). Its arrays (public attributes, per pairable (geom, bar) pair) are what the C kernel
(:mod:`brachiation_mj.suite.batched.kernel`) reads to compute the same bound.
"""

from __future__ import annotations

from types import SimpleNamespace

import mujoco
import numpy as np

from brachiation_mj.mjcf import conventions as bm_model
from brachiation_mj.mjcf.conventions import COLLISION_GEOMS
from brachiation_mj.suite.swing import TOUCH_TOLERANCE


class ContactFreeSteps:
    """Which environments cannot touch a bar during their next step, to step them with MuJoCo's
    contact and constraint stages disabled (``opt.disableflags`` per simulation).

    With no contact and the grasp equality off, this model has no constraint at all (no joint
    limits, no dry friction), so both stages produce nothing and the step is bit-identical;
    they only cost time (about a quarter of a step, mostly the broadphase). An environment is
    skipped when every robot collision geom that can collide with a bar (the hand's per its
    state; arm1 never with bar_pivot, the model's exclude) stays farther than
    :data:`TOUCH_TOLERANCE` from it throughout the step, by this bound: a point of the robot
    moves at most ``h * sum_j (|theta_j'| + h * QDD_MAX) * L_jg`` in a step of ``h``, where
    ``L_jg`` bounds its distance from joint j (the chain lengths), if no joint accelerates
    faster than :attr:`QDD_MAX`; the distance to a bar (a capsule along y) is bounded below by
    the distance in the x-z plane. After the step, an environment whose joint velocities
    changed by more than ``h * QDD_MAX`` is stepped again from its saved state with contacts.
    :meth:`clear_steps` extends the bound over the next k steps (speeds growing by at most
    ``h * QDD_MAX`` a step), so that an env's bound is computed once per k steps.
    """

    #: Joint acceleration (rad/s^2) assumed in the bound, checked after each step; the motors
    #: at full supply and gravity give a few hundred, uniform random actions up to about 1,140
    #: (the free arm 2 with the hand open): above that an env's step is taken again.
    QDD_MAX = 1200.0
    #: Extra clearance (m) beyond twice the motion bound.
    CLEARANCE = 0.001
    #: The most steps one bound covers: an env found clear for k steps is stepped without
    #: contacts for k steps before its bound is computed again.
    MAX_STEPS = 32
    FAR = 1e3  # m, the half margin of a pair that cannot collide (the open hand's)
    #: The disable flags of a contact-free step.
    FLAGS = mujoco.mjtDisableBit.mjDSBL_CONTACT | mujoco.mjtDisableBit.mjDSBL_CONSTRAINT

    def __init__(self, model: mujoco.MjModel, link2_geoms: np.ndarray):
        self.h = float(model.opt.timestep)
        self.geoms = np.array([model.geom(n).id for n in COLLISION_GEOMS])
        bars = np.array([model.geom(n).id for n in bm_model.BARS])
        d = mujoco.MjData(model)
        mujoco.mj_kinematics(model, d)
        self.bar_x, self.bar_z = d.geom_xpos[bars, 0].copy(), d.geom_xpos[bars, 2].copy()  # static
        self.half = model.geom_size[self.geoms, 1].copy()
        radius = model.geom_size[self.geoms, 0][:, None] + model.geom_size[bars, 0][None, :]
        self.gap = radius + TOUCH_TOLERANCE  # (G, 3): surface gap plus the radii
        excluded = {(int(s) >> 16, int(s) & 0xFFFF) for s in model.exclude_signature}
        pairable = np.zeros((len(self.geoms), len(bars)), dtype=bool)
        for a, g in enumerate(self.geoms):
            for c, bar in enumerate(bars):
                b1, b2 = sorted((int(model.geom_bodyid[g]), int(model.geom_bodyid[bar])))
                pairable[a, c] = (
                    bool(
                        model.geom_contype[g] & model.geom_conaffinity[bar]
                        or model.geom_contype[bar] & model.geom_conaffinity[g]
                    )
                    and (b1, b2) not in excluded
                )
        self.pairable = pairable
        self.link2 = np.isin(self.geoms, link2_geoms)
        # the pairs that can collide, as (geom index, bar index) arrays, link 2's first (their
        # margins are replaced while the hand is open: one slice)
        pair_geom, pair_bar = np.nonzero(pairable)
        order = np.argsort(~self.link2[pair_geom], kind="stable")
        self.pair_geom, self.pair_bar = pair_geom[order], pair_bar[order]
        self.pair_link2 = self.link2[self.pair_geom]
        self.n_link2 = int(np.count_nonzero(self.pair_link2))
        # the columns of each geom's centre (x, z) in geom_xpos and of its local z axis in
        # geom_xmat, each env's row flattened; per pair, x rows then z rows (2P): the geom's
        # rows among those columns, its bar's x and z
        self.xz_cols = np.concatenate([3 * self.geoms, 3 * self.geoms + 2])
        self.axis_cols = np.concatenate([9 * self.geoms + 2, 9 * self.geoms + 8])
        self.pair_rows = np.concatenate([self.pair_geom, self.pair_geom + len(self.geoms)])
        self.pair_bar_xz = np.concatenate([self.bar_x[self.pair_bar], self.bar_z[self.pair_bar]])[:, None]
        self.pair_half2 = np.tile(self.half[self.pair_geom], 2)[:, None]
        self.pair_gap_clearance = (self.gap[self.pair_geom, self.pair_bar] + self.CLEARANCE)[:, None]
        # L[j, g]: bound of the distance of geom g's points from joint j's axis (0 if j does
        # not move g): joint offset + the bodies' offsets down the chain + the geom's reach
        joints = [model.joint(n) for n in bm_model.JOINTS]
        self.dofs = np.array([j.dofadr[0] for j in joints])
        L = np.zeros((len(joints), len(self.geoms)))
        for a, g in enumerate(self.geoms):
            reach = np.linalg.norm(model.geom_pos[g]) + model.geom_size[g, 1] + model.geom_size[g, 0]
            chain, body = [], int(model.geom_bodyid[g])
            while body != 0:
                chain.append(body)
                body = int(model.body_parentid[body])
            for k, joint in enumerate(joints):
                jb = int(joint.bodyid[0])
                if jb in chain:
                    path = chain[: chain.index(jb)]  # bodies below the joint's body
                    L[k, a] = np.linalg.norm(joint.pos) + reach + sum(np.linalg.norm(model.body_pos[b]) for b in path)
        self.L = L
        self.pair_L_h = self.h * L[:, self.pair_geom].T  # (P, J)
        self.pair_accel = (self.h * self.h * self.QDD_MAX * L[:, self.pair_geom].sum(axis=0))[:, None]  # (P, 1)
        self.pair_v0 = 0.5 * self.pair_accel
        self._works: dict[int, SimpleNamespace] = {}

    def clear_steps(
        self,
        geom_xpos: np.ndarray,
        geom_xmat: np.ndarray,
        qvel: np.ndarray,
        hand_open: np.ndarray,
        ids: np.ndarray | None = None,
    ) -> np.ndarray:
        """(n,) int: for each env (of ``ids``, default all), how many next steps (0 to
        :attr:`MAX_STEPS`) cannot bring a geom within the touch gap of a bar.

        Over k steps the joint speeds stay below ``|theta'| + s * h * QDD_MAX`` at step s
        (checked after each step), so geom g moves at most ``sum_{s<k} motion_s``, motion_s =
        ``h * sum_j (|theta_j'| + (s + 1) * h * QDD_MAX) * L_jg``, that is ``k * v + k (k + 1)
        / 2 * a`` with v = ``h * sum_j |theta_j'| L_jg`` and a = ``h^2 QDD_MAX sum_j L_jg``; k
        steps are clear when the distance exceeds twice that plus :attr:`CLEARANCE` (for
        k = 1: twice the one-step motion), and the largest such k solves a quadratic.
        Computed over the pairable (geom, bar) pairs with the envs along the last axis, in
        buffers made once per number of envs (:meth:`_work`), so that each numpy operation is
        one loop over contiguous rows of n."""
        n_all = len(qvel)
        w = self._work(n_all)
        rows = w.envs if ids is None else np.asarray(ids)
        n, P = len(rows), w.P
        u, ax, prod = (b[: 2 * P * n].reshape(2 * P, n) for b in (w.u, w.ax, w.prod))
        t, v, root = (b[: P * n].reshape(P, n) for b in (w.t, w.v, w.root))
        # (2P, n), x rows then z rows: bar - geom centre (u), the geom's half axis (ax); the
        # envs' rows, then the geoms' columns, then each pair's (cheaper than one 2-d gather)
        sel = slice(None) if ids is None else rows
        c = geom_xpos.reshape(n_all, -1)[sel][:, self.xz_cols].T  # (2G, n)
        np.subtract(self.pair_bar_xz, c[self.pair_rows], out=u)
        m = geom_xmat.reshape(n_all, -1)[sel][:, self.axis_cols].T  # local z axis, x then z
        np.multiply(m[self.pair_rows], self.pair_half2, out=ax)
        np.multiply(u, ax, out=prod)
        np.add(prod[:P], prod[P:], out=t)  # u . a
        np.multiply(ax, ax, out=prod)
        ab2 = np.add(prod[:P], prod[P:], out=prod[:P])  # a . a
        np.divide(t, np.maximum(ab2, 1e-300, out=ab2), out=t)
        np.minimum(np.maximum(t, -1.0, out=t), 1.0, out=t)  # the segment's nearest point
        ax3, u3 = ax.reshape(2, P, n), u.reshape(2, P, n)
        np.multiply(ax3, t, out=ax3)
        np.subtract(u3, ax3, out=u3)
        np.multiply(u, u, out=u)
        margin = np.add(u[:P], u[P:], out=u[:P])
        np.sqrt(margin, out=margin)  # (P, n): distance in x-z
        np.subtract(margin, self.pair_gap_clearance, out=margin)
        np.maximum(margin, 0.0, out=margin)  # within the margin already: k = 0
        open_ = hand_open if ids is None else hand_open[rows]
        if open_.any():  # an open hand collides with nothing
            np.copyto(margin[: self.n_link2], 2.0 * self.FAR, where=open_)
        np.matmul(self.pair_L_h, np.abs(qvel[rows[:, None], self.dofs]).T, out=v)  # (P, n)
        np.add(v, self.pair_v0, out=v)  # k (v + a/2) + k^2 a/2 < m/2: the positive root
        np.multiply(v, v, out=root)
        np.add(root, np.multiply(self.pair_accel, margin, out=prod[P:]), out=root)
        np.sqrt(root, out=root)
        np.add(root, v, out=root)
        np.divide(margin, root, out=margin)  # 2 (m/2) / (b + sqrt(b^2 + a m))
        k = margin.min(axis=0)
        k -= 1e-9  # strictly below the root
        np.fmax(k, 0.0, out=k)  # (and 0 for a NaN state)
        np.minimum(k, self.MAX_STEPS, out=k)
        return k.astype(np.int64)

    def _work(self, n: int) -> SimpleNamespace:
        """Work buffers of :meth:`clear_steps` for up to n envs (made once per n)."""
        if n not in self._works:
            P = len(self.pair_geom)
            self._works[n] = SimpleNamespace(
                P=P,
                envs=np.arange(n),
                u=np.empty(2 * P * n),
                ax=np.empty(2 * P * n),
                prod=np.empty(2 * P * n),
                t=np.empty(P * n),
                v=np.empty(P * n),
                root=np.empty(P * n),
            )
        return self._works[n]

    def far(self, geom_xpos: np.ndarray, geom_xmat: np.ndarray, qvel: np.ndarray, hand_open: np.ndarray) -> np.ndarray:
        """(n,) bool: the envs whose next step cannot bring a geom within the touch gap."""
        return self.clear_steps(geom_xpos, geom_xmat, qvel, hand_open) > 0

    def held(self, qvel_before: np.ndarray, qvel_after: np.ndarray) -> np.ndarray:
        """(B,) bool: the joint velocities changed by at most h * QDD_MAX in the step."""
        change = np.abs(qvel_after[:, self.dofs] - qvel_before[:, self.dofs])
        return (change <= self.h * self.QDD_MAX).all(axis=1)


__all__ = ["ContactFreeSteps"]
