"""Batched swing_grasp: B episodes stepped together in MuJoCo's C code, as a Gymnasium VectorEnv.

``make(task, num_envs=B, seed=S)`` returns a :class:`gymnasium.vector.VectorEnv` whose B
environments are the dm_control task ``task`` (``swing_grasp`` or ``swing_grasp_exact`` of
:mod:`brachiation_mj.suite.brachiation`, the specification), stepped by one
:class:`mujoco.batch.Batch` on a thread pool; the task's release, contact, grasp, reward and
termination rules run in numpy over the batch. Transitions equal the dm_control task's:

* **Seeds.** Environment ``i`` of ``make(task, num_envs=B, seed=S)`` is
  ``suite.load("brachiation", task, task_kwargs={"random": S + i, ...})``: its start noise comes
  from its own ``RandomState(S + i)``, and each of its resets (``reset()`` or an autoreset) draws
  the next start from that RandomState, as dm_control's ``env.reset()`` does. ``reset(seed=s)``
  reseeds environment ``i`` with ``s + i`` (a sequence of B seeds sets each), ``seed=None`` keeps
  drawing. ``seed=None`` in ``make`` leaves the RandomStates unseeded (not reproducible).
* **Actions** ``(B, 2)``, fractions of the 24 V supply in the order (shoulder2_motor,
  shoulder1_motor), clipped to [-1, 1]; read as float64 (a float32 array is widened exactly).
* **Observations** ``(B, 14)`` float32: the task's observation dict flattened in the order of
  :data:`OBSERVATION_LAYOUT` -- sin(theta1..3), cos(theta1..3) (6), joint velocities in rad/s
  (3), hook2_tip -> bar_target (x, z) in m (2), hook2_tip's velocity (x, z) in m/s (2), time
  remaining in s (1) -- the same float64 values as the dm_control task's, cast to float32.
* **Rewards** float64, equal to the task's; ``terminations`` where dm_control's discount is 0
  (grasp, wrong bar, other part on a bar, divergence), ``truncations`` at the step limit
  (the 1.5 s time limit, discount 1).
* **Autoreset** as Gymnasium 1.x's default, ``AutoresetMode.NEXT_STEP`` (in ``metadata``): the
  step after an environment's episode ended resets it and ignores its action, returning the
  first observation with reward 0 -- what dm_control's ``env.step`` does after a LAST step.
* ``info["status"]``: each environment's outcome so far, an index into :data:`STATUSES`.
* ``swing_grasp_rl`` (:mod:`brachiation_mj.suite.swing_rl`): each step is 5 physics steps with
  the action held, the rules run after each, the reward (its ``shaped_reward``) once at the end.

How each of the task's readings is obtained per step (the batch returns states, not
MjData objects):

* Positions, joint values and the time come from the batch's bound fields after
  ``Batch.step(stage=mjSTAGE_POS)``, which computes the position stage at the new state as
  dm_control's ``mj_step1`` after each step does (collisions included).
* hook2_tip's velocity, which the task reads with ``mj_objectVelocity(..., flg_local=0)`` after
  ``mj_step1``'s velocity stage, is computed from the position stage's ``cdof`` and
  ``subtree_com`` and the state's ``qvel`` with MuJoCo's own sums (:class:`_HandVelocity`), so
  the velocity stage's passive and bias forces at the new state, which nothing reads, are not
  computed. That is used only where it equals a ``framelinvel`` sensor of the batch's model bit
  for bit (checked once a process on 2,000 random states; ``hand_velocity_source``); else
  the step computes the velocity stage too (``mjSTAGE_VEL``) and the sensor is read. Sensors
  do not act on the dynamics.
* Contacts: the batch's ``ncon`` is MuJoCo's own count of listed contacts at the new state; in
  this model only robot geoms and bars can collide, so ``ncon == 0`` is an empty
  ``bar_contacts()``. For the few environments with ``ncon > 0`` (a part within the 0.5 mm
  touch gap of a bar), the contact list is recomputed by ``mj_kinematics`` and
  ``mj_collision`` in one scratch MjData at that environment's state and hand (open or closed):
  the same C functions on the same inputs, hence the same contacts.
* The hand opening and closing is each environment's ``geom_contype``/``geom_conaffinity``
  (``Batch.expand``), switched as the task's hand (``Physics.hand2.open()``/``close()``) does.
* Distances are ``sqrt(v @ v)`` through ``np.vecdot`` (numpy's dot kernel, as the task's
  ``v.dot(v)``) and the reward's square through ``np.float_power`` (C ``pow`` per element, as
  numpy's scalar ``x ** 2``), so the float64 values are bit-identical.
* Divergence: the batch's per-simulation warning counters; a simulation whose counters rise is
  restored to its state before the step, as the task's Physics does.
* Envs that provably cannot come within the touch gap of a bar during the next k steps (a
  motion bound, :class:`_ContactFreeSteps`, k up to 32, checked after each step) are stepped
  with MuJoCo's contact and constraint stages off: with no contact and the grasp equality off
  this model has no constraint, so those stages produce nothing and the step is
  bit-identical, and cheaper.
* The batch steps a copy of the model without cameras, lights, the sites nothing reads,
  collision-free geoms and the energy computation, none of which enters the dynamics or the
  observations, with MuJoCo's
  profiler off during the env's calls (:class:`_ProfilerOff`: the Python bindings' clock
  costs a third of a contact-free RK4 step).
* Where a C compiler is found, the step's bookkeeping (the actions' clipping, the saved
  state, the contact-free bound, the detection flags, the observation, the step counts) runs
  in C (:mod:`.vector_kernel`), the same computations as the numpy methods here, which remain
  the specification and the fallback (``bound_backend``). The reward's exponent is computed
  there too (with numpy's own BLAS dot, where that equals numpy's distances); its ``exp``, the
  contact lists, the touches, the release of an env that touches something and a release
  within 1e-12 of its distance stay in numpy.
* Resets run the task's own ``initialize_episode`` (a :class:`SwingGrasp` per environment, holding
  its RandomState) on one scratch Physics, and copy the resulting MuJoCo state into the batch.
"""

from __future__ import annotations

import ctypes
import inspect
import os
import threading
from pathlib import Path
from types import SimpleNamespace
from collections.abc import Sequence
from typing import Any

import gymnasium
import mujoco
import mujoco.batch
import numpy as np
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from brachiation_mj._checks import MAX_SEED, check_choice, check_int
from brachiation_mj.errors import ParameterError, StateError
from brachiation_mj.mjcf import conventions as bm_model

# The task this module vectorizes: every rule and constant comes from it.
from brachiation_mj.mjcf.conventions import COLLISION_GEOMS  # noqa: E402
from brachiation_mj.mjcf.hands import HAND2, grasp_equality  # noqa: E402
from brachiation_mj.suite.physics import _INVALID_PHYSICS_STATE, _WARNING_NAMES, Physics  # noqa: E402
from brachiation_mj.suite.swing import (  # noqa: E402
    _GAUSSIAN_SCALE,
    _PIVOT,
    _REAR,
    _TARGET,
    DIVERGED,
    GRASPED,
    OTHER_PART,
    RUNNING,
    SUITE,
    TIME_LIMIT,
    TOUCH_TOLERANCE,
    WRONG_BAR,
    SwingGrasp,
    get_model_and_assets,
)
from brachiation_mj.suite.swing_rl import SUB_STEPS, SwingGraspRL, shaped_reward  # noqa: E402
from brachiation_mj.suite import vector_kernel  # noqa: E402

_HAND = HAND2.finger_geoms[0]  # the finger that grasps
_LINK2 = HAND2.open_geoms  # the geoms opened while the hand lets go
GRASP_EQUALITY = grasp_equality(HAND2, _TARGET)
RELEASE_DISTANCE = HAND2.release_distance_m

#: Tasks available batched.
TASKS: tuple[str, ...] = ("swing_grasp", "swing_grasp_exact", "swing_grasp_rl")
#: Tasks with several physics steps per action (swing_rl: detection after each, reward once).
_SUB_STEPS = {"swing_grasp_rl": SUB_STEPS}
#: Statuses of ``info["status"]``, by index (the values of ``Outcome.status``).
STATUSES: tuple[str, ...] = (RUNNING, GRASPED, WRONG_BAR, OTHER_PART, DIVERGED, TIME_LIMIT)
#: The flat observation: (key of the task's observation dict, width), in order.
OBSERVATION_LAYOUT: tuple[tuple[str, int], ...] = (
    ("orientations", 6), ("velocity", 3), ("hand_to_target", 2), ("hand_velocity", 2),
    ("time_remaining", 1),
)
OBSERVATION_SIZE: int = sum(n for _, n in OBSERVATION_LAYOUT)
_HAND_VELOCITY_SENSOR = "vector_hand_linvel"
_STATE_SPEC = mujoco.mjtState.mjSTATE_INTEGRATION
_STAGE_VEL = mujoco.mjtStage.mjSTAGE_VEL.value
_STAGE_POS = mujoco.mjtStage.mjSTAGE_POS.value
_CODE = {s: i for i, s in enumerate(STATUSES)}
_RUNNING, _GRASPED, _TIME_LIMIT, _DIVERGED = (_CODE[s] for s in (RUNNING, GRASPED, TIME_LIMIT,
                                                                 DIVERGED))
_WRONG_BAR, _OTHER_PART = _CODE[WRONG_BAR], _CODE[OTHER_PART]
#: Noise half-widths (rad, rad/s) of the tasks without noise arguments (their factories pass 0).
_NO_NOISE = {"angle_noise": 0.0, "velocity_noise": 0.0}


class _ProfilerOff:
    """A context in which MuJoCo's built-in profiler is off: ``mjcb_time`` NULL, restored after.

    The Python bindings install a clock (``clock_gettime``) as ``mjcb_time``, which MuJoCo
    calls at the start and end of every timed stage -- about 30 calls per RK4 step of this
    model, a third of a contact-free step's time. Nothing here reads ``mjData.timer``; the
    physics does not depend on it. ``mujoco.set_mjcb_time(None)`` keeps the bindings' clock,
    so the pointer is written through ctypes in the loaded ``libmujoco``; where the library is
    not found the context does nothing. While it is entered, ``mjData.timer`` of any MjData
    stepped in the process (another Python thread's too) stops accumulating.
    """

    def __init__(self) -> None:
        self._pointer: ctypes.c_void_p | None = None
        self._saved: int | None = None
        self._depth = 0  # nested or concurrent entries: the outermost saves and restores
        self._lock = threading.Lock()
        here = Path(mujoco.__file__).parent
        for name in ("libmujoco.so." + mujoco.__version__, "libmujoco.dylib",
                     "libmujoco." + mujoco.__version__ + ".dylib", "mujoco.dll"):
            if (here / name).exists():
                try:
                    self._pointer = ctypes.c_void_p.in_dll(ctypes.CDLL(str(here / name)),
                                                           "mjcb_time")
                except (OSError, ValueError):  # pragma: no cover - another build of MuJoCo
                    self._pointer = None
                break

    @property
    def available(self) -> bool:
        """Whether the profiler can be switched off (libmujoco found)."""
        return self._pointer is not None

    def __enter__(self) -> _ProfilerOff:
        if self._pointer is not None:
            with self._lock:
                if self._depth == 0:
                    self._saved = self._pointer.value
                    self._pointer.value = None
                self._depth += 1
        return self

    def __exit__(self, *exc) -> None:
        if self._pointer is not None:
            with self._lock:
                self._depth -= 1
                if self._depth == 0:
                    self._pointer.value = self._saved


_PROFILER_OFF = _ProfilerOff()


def _batch_model() -> mujoco.MjModel:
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
    spec.add_sensor(name=_HAND_VELOCITY_SENSOR, type=mujoco.mjtSensor.mjSENS_FRAMELINVEL,
                    objtype=mujoco.mjtObj.mjOBJ_SITE, objname="hook2_tip")
    model = spec.compile()
    model.opt.enableflags &= ~int(mujoco.mjtEnableBit.mjENBL_ENERGY)
    return model


class _HandVelocity:
    """hook2_tip's world-frame linear velocity (x, z) in m/s from position-stage fields.

    The task reads it with ``mj_objectVelocity(site, flg_local=0)``, and the batch model's
    ``framelinvel`` sensor computes the same. Both need the velocity stage at the new state.
    Here the body velocity ``cvel`` of the hand's body is summed as ``mj_comVel`` sums it: the
    chain's dofs from the root out, ``cvel += cdof * qvel``, starting from the world's zeros.
    The site's velocity is then ``mju_transformSpatial`` to the site (the linear part minus
    (site - subtree_com of the root) x angular). The batch can then stop its step at the position
    stage: the velocity stage's passive and bias forces at the new state are never read, and
    skipping them saves about a tenth of a contact-free step.

    It is used only where it equals the sensor bit for bit (:func:`_hand_velocity_exact`,
    checked on 2,000 random states once a process). The sums are plain IEEE products and sums,
    as MuJoCo's ``mju_addToScl`` does them here; a build of MuJoCo that fuses them (FMA) fails the
    check, and the env then reads the sensor after the full velocity stage. Only chains of
    hinge or slide joints, one per body, are handled (:attr:`valid`)."""

    def __init__(self, model: mujoco.MjModel, site: str = "hook2_tip"):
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
                if int(model.jnt_type[model.dof_jntid[dof]]) not in (int(mujoco.mjtJoint.mjJNT_HINGE),
                                                                     int(mujoco.mjtJoint.mjJNT_SLIDE)):
                    self.valid = False
                dofs.append(dof)
        self.dofs = np.array(dofs, dtype=np.int64)

    def compute(self, cdof: np.ndarray, qvel: np.ndarray, site_xpos: np.ndarray,
                subtree_com: np.ndarray) -> np.ndarray:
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


_HAND_VELOCITY_EXACT: bool | None = None


def _hand_velocity_exact(model: mujoco.MjModel, n: int = 2000) -> bool:
    """Whether :class:`_HandVelocity` equals the model's ``framelinvel`` sensor (which is
    ``mj_objectVelocity``) bit for bit on ``n`` random states (angles in [-6, 6] rad, speeds in
    [-30, 30] rad/s): checked once a process."""
    global _HAND_VELOCITY_EXACT
    if _HAND_VELOCITY_EXACT is None:
        hv = _HandVelocity(model)
        if not hv.valid:
            _HAND_VELOCITY_EXACT = False
            return False
        d = mujoco.MjData(model)
        rng = np.random.default_rng(12)
        adr = int(model.sensor(_HAND_VELOCITY_SENSOR).adr[0])
        cdof, qvel = np.empty((n, model.nv, 6)), np.empty((n, model.nv))
        site, com = np.empty((n, model.nsite, 3)), np.empty((n, model.nbody, 3))
        want = np.empty((n, 2))
        for i in range(n):
            d.qpos[:] = rng.uniform(-6.0, 6.0, model.nq)
            d.qvel[:] = rng.uniform(-30.0, 30.0, model.nv)
            mujoco.mj_forward(model, d)
            cdof[i], qvel[i], site[i], com[i] = d.cdof, d.qvel, d.site_xpos, d.subtree_com
            want[i] = d.sensordata[adr], d.sensordata[adr + 2]
        _HAND_VELOCITY_EXACT = bool(np.array_equal(hv.compute(cdof, qvel, site, com), want))
    return _HAND_VELOCITY_EXACT


class _ContactFreeSteps:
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
    _FAR = 1e3  # m, the half margin of a pair that cannot collide (the open hand's)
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
                pairable[a, c] = (bool(model.geom_contype[g] & model.geom_conaffinity[bar]
                                       or model.geom_contype[bar] & model.geom_conaffinity[g])
                                  and (b1, b2) not in excluded)
        self.pairable = pairable
        self.link2 = np.isin(self.geoms, link2_geoms)
        # the pairs that can collide, as (geom index, bar index) arrays, link 2's first (their
        # margins are replaced while the hand is open: one slice)
        pair_geom, pair_bar = np.nonzero(pairable)
        order = np.argsort(~self.link2[pair_geom], kind="stable")
        self._pair_geom, self._pair_bar = pair_geom[order], pair_bar[order]
        self._pair_link2 = self.link2[self._pair_geom]
        self._n_link2 = int(np.count_nonzero(self._pair_link2))
        # the columns of each geom's centre (x, z) in geom_xpos and of its local z axis in
        # geom_xmat, each env's row flattened; per pair, x rows then z rows (2P): the geom's
        # rows among those columns, its bar's x and z
        self._xz_cols = np.concatenate([3 * self.geoms, 3 * self.geoms + 2])
        self._axis_cols = np.concatenate([9 * self.geoms + 2, 9 * self.geoms + 8])
        self._pair_rows = np.concatenate([self._pair_geom, self._pair_geom + len(self.geoms)])
        self._pair_bar_xz = np.concatenate([self.bar_x[self._pair_bar],
                                            self.bar_z[self._pair_bar]])[:, None]
        self._pair_half2 = np.tile(self.half[self._pair_geom], 2)[:, None]
        self._pair_gap_clearance = (self.gap[self._pair_geom, self._pair_bar]
                                    + self.CLEARANCE)[:, None]
        # L[j, g]: bound of the distance of geom g's points from joint j's axis (0 if j does
        # not move g): joint offset + the bodies' offsets down the chain + the geom's reach
        joints = [model.joint(n) for n in bm_model.JOINTS]
        self.dofs = np.array([j.dofadr[0] for j in joints])
        L = np.zeros((len(joints), len(self.geoms)))
        for a, g in enumerate(self.geoms):
            reach = (np.linalg.norm(model.geom_pos[g]) + model.geom_size[g, 1]
                     + model.geom_size[g, 0])
            chain, body = [], int(model.geom_bodyid[g])
            while body != 0:
                chain.append(body)
                body = int(model.body_parentid[body])
            for k, joint in enumerate(joints):
                jb = int(joint.bodyid[0])
                if jb in chain:
                    path = chain[: chain.index(jb)]  # bodies below the joint's body
                    L[k, a] = (np.linalg.norm(joint.pos) + reach
                               + sum(np.linalg.norm(model.body_pos[b]) for b in path))
        self.L = L
        self._pair_L_h = self.h * L[:, self._pair_geom].T                      # (P, J)
        self._pair_accel = (self.h * self.h * self.QDD_MAX
                            * L[:, self._pair_geom].sum(axis=0))[:, None]        # (P, 1)
        self._pair_v0 = 0.5 * self._pair_accel
        self._works: dict[int, SimpleNamespace] = {}

    def clear_steps(self, geom_xpos: np.ndarray, geom_xmat: np.ndarray, qvel: np.ndarray,
                    hand_open: np.ndarray, ids: np.ndarray | None = None) -> np.ndarray:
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
        u, ax, prod = (b[:2 * P * n].reshape(2 * P, n) for b in (w.u, w.ax, w.prod))
        t, v, root = (b[:P * n].reshape(P, n) for b in (w.t, w.v, w.root))
        # (2P, n), x rows then z rows: bar - geom centre (u), the geom's half axis (ax); the
        # envs' rows, then the geoms' columns, then each pair's (cheaper than one 2-d gather)
        sel = slice(None) if ids is None else rows
        c = geom_xpos.reshape(n_all, -1)[sel][:, self._xz_cols].T    # (2G, n)
        np.subtract(self._pair_bar_xz, c[self._pair_rows], out=u)
        m = geom_xmat.reshape(n_all, -1)[sel][:, self._axis_cols].T  # local z axis, x then z
        np.multiply(m[self._pair_rows], self._pair_half2, out=ax)
        np.multiply(u, ax, out=prod)
        np.add(prod[:P], prod[P:], out=t)                     # u . a
        np.multiply(ax, ax, out=prod)
        ab2 = np.add(prod[:P], prod[P:], out=prod[:P])        # a . a
        np.divide(t, np.maximum(ab2, 1e-300, out=ab2), out=t)
        np.minimum(np.maximum(t, -1.0, out=t), 1.0, out=t)    # the segment's nearest point
        ax3, u3 = ax.reshape(2, P, n), u.reshape(2, P, n)
        np.multiply(ax3, t, out=ax3)
        np.subtract(u3, ax3, out=u3)
        np.multiply(u, u, out=u)
        margin = np.add(u[:P], u[P:], out=u[:P])
        np.sqrt(margin, out=margin)                           # (P, n): distance in x-z
        np.subtract(margin, self._pair_gap_clearance, out=margin)
        np.maximum(margin, 0.0, out=margin)                   # within the margin already: k = 0
        open_ = hand_open if ids is None else hand_open[rows]
        if open_.any():                                       # an open hand collides with nothing
            np.copyto(margin[:self._n_link2], 2.0 * self._FAR, where=open_)
        np.matmul(self._pair_L_h, np.abs(qvel[rows[:, None], self.dofs]).T, out=v)  # (P, n)
        np.add(v, self._pair_v0, out=v)       # k (v + a/2) + k^2 a/2 < m/2: the positive root
        np.multiply(v, v, out=root)
        np.add(root, np.multiply(self._pair_accel, margin, out=prod[P:]), out=root)
        np.sqrt(root, out=root)
        np.add(root, v, out=root)
        np.divide(margin, root, out=margin)                   # 2 (m/2) / (b + sqrt(b^2 + a m))
        k = margin.min(axis=0)
        k -= 1e-9                                             # strictly below the root
        np.fmax(k, 0.0, out=k)                                # (and 0 for a NaN state)
        np.minimum(k, self.MAX_STEPS, out=k)
        return k.astype(np.int64)

    def _work(self, n: int) -> SimpleNamespace:
        """Work buffers of :meth:`clear_steps` for up to n envs (made once per n)."""
        if n not in self._works:
            P = len(self._pair_geom)
            self._works[n] = SimpleNamespace(
                P=P, envs=np.arange(n),
                u=np.empty(2 * P * n), ax=np.empty(2 * P * n), prod=np.empty(2 * P * n),
                t=np.empty(P * n), v=np.empty(P * n), root=np.empty(P * n))
        return self._works[n]

    def far(self, geom_xpos: np.ndarray, geom_xmat: np.ndarray, qvel: np.ndarray,
            hand_open: np.ndarray) -> np.ndarray:
        """(n,) bool: the envs whose next step cannot bring a geom within the touch gap."""
        return self.clear_steps(geom_xpos, geom_xmat, qvel, hand_open) > 0

    def held(self, qvel_before: np.ndarray, qvel_after: np.ndarray) -> np.ndarray:
        """(B,) bool: the joint velocities changed by at most h * QDD_MAX in the step."""
        change = np.abs(qvel_after[:, self.dofs] - qvel_before[:, self.dofs])
        return (change <= self.h * self.QDD_MAX).all(axis=1)


def _state_offset(state: np.ndarray, view: np.ndarray) -> int:
    """The column of the (B, nstate) ``state`` rows where a bound view of them starts."""
    start = view.__array_interface__["data"][0] - state.__array_interface__["data"][0]
    if view.strides[0] != state.strides[0] or start % state.strides[1]:
        raise StateError("not a view of the state rows")  # pragma: no cover
    return start // state.strides[1]


def _task_parameters(task: str, task_kwargs: dict[str, Any]) -> dict[str, Any]:
    """SwingGrasp's arguments for ``task`` with ``task_kwargs``: defaults from the factory."""
    factory = SUITE[task]
    params = inspect.signature(factory).parameters
    valid = [p for p in params if p not in ("random", "environment_kwargs")]
    unknown = sorted(set(task_kwargs) - set(valid))
    if unknown:
        raise ParameterError(f"unknown task_kwargs {unknown} for {task}; valid: {', '.join(valid)}")
    out = {name: params[name].default for name in valid}
    out.update(task_kwargs)
    for name, value in _NO_NOISE.items():
        out.setdefault(name, value)
    return out


class BrachiationVectorEnv(gymnasium.vector.VectorEnv):
    """B environments of a swing_grasp task stepped together (see the module docstring)."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, task: str = "swing_grasp", num_envs: int = 1, seed: int | None = None,
                 nthread: int | None = None, **task_kwargs):
        """``task``: one of :data:`TASKS`; ``num_envs`` >= 1; ``seed``: integer >= 0 or None;
        ``nthread``: threads of the batch (default: the CPUs, at most ``num_envs``);
        ``task_kwargs``: the task factory's (time_limit in s, capture_radius in m, ...)."""
        check_choice("task", task, TASKS)
        self.num_envs = check_int("num_envs", num_envs, low=1)
        if seed is not None:
            check_int("seed", seed, low=0, high=MAX_SEED + 1 - self.num_envs)
        if nthread is None:
            nthread = min(self.num_envs, os.cpu_count() or 1)
        nthread = check_int("nthread", nthread, low=1)
        self.task_name = task
        p = _task_parameters(task, task_kwargs)
        if p.get("randomize") is not None:
            raise ParameterError("randomize is not supported by the batched environment yet; "
                                 "use suite.load(..., task_kwargs={'randomize': ...})")
        self._sub_steps = _SUB_STEPS.get(task, 1)
        task_class = SwingGraspRL if task == "swing_grasp_rl" else SwingGrasp
        self._tasks = [
            task_class(p["angle_noise"], p["velocity_noise"], p["capture_radius"],
                       p["max_grasp_speed"], time_limit=p["time_limit"],
                       random=None if seed is None else seed + i)
            for i in range(self.num_envs)
        ]
        first = self._tasks[0]
        self.time_limit_s: float = first.time_limit
        self.capture_radius_m: float = first.capture_radius
        self.max_grasp_speed_mps: float = first.max_grasp_speed
        self._reward_margin = first._reward_margin  # m, the Gaussian's margin (the task's)

        # the scratch Physics: resets (the task's initialize_episode) and contact lists
        self._physics = Physics.from_xml_string(*get_model_and_assets())
        ps = self._physics
        self._pm, self._pd = ps.model.ptr, ps.data.ptr
        model = _batch_model()
        if mujoco.mj_stateSize(model, _STATE_SPEC) != mujoco.mj_stateSize(self._pm, _STATE_SPEC):
            raise StateError("the batch model's state differs from the task's")  # pragma: no cover
        self._dt = float(model.opt.timestep)
        # dm_control's control.Environment: one physics step per action (control timestep DT)
        self._step_limit = self.time_limit_s / (self._dt * self._sub_steps)
        self._batch = mujoco.batch.Batch(model, self.num_envs, nthread)
        b = self._batch
        self._state = b.state
        self._qpos, self._qvel, self._ctrl = b.bind("qpos"), b.bind("qvel"), b.bind("ctrl")
        self._time, self._eq_active = b.bind("time"), b.bind("eq_active")
        self._site_xpos, self._xpos = b.bind("site_xpos"), b.bind("xpos")
        self._sensordata, self._ncon = b.bind("sensordata"), b.bind("ncon")
        self._contype, self._conaffinity = b.expand("geom_contype"), b.expand("geom_conaffinity")
        self._warning_number = b.warning[..., 1]  # mjWarningStat (lastinfo, number)
        self._joint_ids = np.array([model.joint(n).qposadr[0] for n in bm_model.JOINTS])
        self._dof_ids = np.array([model.joint(n).dofadr[0] for n in bm_model.JOINTS])
        self._hand_site = model.site("hook2_tip").id
        # hook2_tip's velocity: computed from the position stage where that is exact (the step
        # then stops at mjSTAGE_POS), else the sensor after the velocity stage
        self._hand_vel = _HandVelocity(model)
        #: Where hook2_tip's velocity comes from: ``"computed"`` (:class:`_HandVelocity`, the
        #: step stopping at the position stage) or ``"sensor"`` (after the velocity stage).
        self.hand_velocity_source = "computed" if _hand_velocity_exact(model) else "sensor"
        self._step_stage = _STAGE_POS if self.hand_velocity_source == "computed" else _STAGE_VEL
        self._cdof, self._subtree_com = b.bind("cdof"), b.bind("subtree_com")
        adr = model.sensor(_HAND_VELOCITY_SENSOR).adr[0]
        self._hand_velocity_cols = np.array([adr, adr + 2])  # (x, z)
        self._target_body = model.body(_TARGET).id
        self._rear_body = model.body(_REAR).id
        self._eq_grasp = model.equality(GRASP_EQUALITY).id
        self._ctrl_max = model.actuator_ctrlrange[:, 1].copy()
        self._link2_geoms = np.array([model.geom(n).id for n in _LINK2])
        # the closed hand's collision filters (the model's), restored at the release
        self._link2_closed = (model.geom_contype[self._link2_geoms].copy(),
                              model.geom_conaffinity[self._link2_geoms].copy())
        self._geom_xpos, self._geom_xmat = b.bind("geom_xpos"), b.bind("geom_xmat")
        self._flags = b.expand("opt.disableflags")
        self._base_flags = int(model.opt.disableflags)
        self._free_flags = self._base_flags | int(_ContactFreeSteps.FLAGS)
        self._contact_free = _ContactFreeSteps(model, self._link2_geoms)
        #: Env steps taken with the contact and constraint stages off (see _ContactFreeSteps).
        self.contact_free_steps = 0
        #: Contact-free env steps taken again with contacts: the bound's acceleration check failed.
        self.redone_steps = 0
        #: Per env: steps left that its last contact-free bound covers (0: compute it again).
        self._clear_left = np.zeros(self.num_envs, dtype=np.int64)

        B = self.num_envs
        self._status = np.zeros(B, dtype=np.int8)
        self._released = np.zeros(B, dtype=bool)
        self._hand_open = np.zeros(B, dtype=bool)  # a fresh task's model has the hand closed
        self._release_time = np.full(B, np.nan)
        self._rejected = np.zeros(B, dtype=np.int64)
        self._steps = np.zeros(B, dtype=np.int64)
        self._needs_reset = np.zeros(B, dtype=bool)
        self._ready = False
        #: MuJoCo's warnings, worded as the task's, of the envs that diverged (by env index).
        self.divergence_messages: dict[int, str] = {}
        # the observation in float64 (the task's values), cast to float32 once per step
        self._obs64 = np.empty((B, OBSERVATION_SIZE))
        # the state columns it reads: theta1..3, their velocities, the time
        qpos_at, qvel_at = _state_offset(self._state, self._qpos), _state_offset(self._state, self._qvel)
        self._qvel_col = qvel_at  # the kernel's hand velocity reads qvel from the state rows
        self._obs_cols = np.concatenate([qpos_at + self._joint_ids, qvel_at + self._dof_ids,
                                         [_state_offset(self._state, self._time[:, None])]])
        hv = self._hand_velocity_cols
        self._hand_velocity_view = self._sensordata[:, hv[0]:hv[1] + 1:hv[1] - hv[0]]
        self._late_time_s = self.time_limit_s - 0.5 * self._dt  # the last step's start
        self._action = np.empty((B, 2))
        # the state and warning counters before a step (restored on divergence), reused
        self._saved = np.empty_like(self._state)
        self._saved_warnings = np.empty_like(self._warning_number)
        # the joint velocities before the step (the bound's check): a view of the saved state
        self._saved_qvel = self._saved[:, qvel_at:qvel_at + model.nv]
        self._dqvel = np.empty_like(self._saved_qvel)
        self._dqvel_max = self._contact_free.h * _ContactFreeSteps.QDD_MAX
        if sorted(self._contact_free.dofs.tolist()) != list(range(model.nv)):
            raise StateError("the bound's joints are not the model's dofs")  # pragma: no cover
        # the codes and constants the C bookkeeping reads (vector_kernel)
        self._running, self._time_limit_code, self._grasped_code = _RUNNING, _TIME_LIMIT, _GRASPED
        self._gaussian_scale = float(_GAUSSIAN_SCALE)
        self._release_distance = float(RELEASE_DISTANCE)
        # the per-step bookkeeping in C where a compiler is found (vector_kernel), else numpy
        self._kernel: vector_kernel.VectorKernel | None = None
        if vector_kernel.available():
            self._kernel = vector_kernel.VectorKernel(self)

        self.single_observation_space = gymnasium.spaces.Box(
            -np.inf, np.inf, shape=(OBSERVATION_SIZE,), dtype=np.float32)
        self.single_action_space = gymnasium.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, B)
        self.action_space = batch_space(self.single_action_space, B)
        if seed is not None:
            self.single_action_space.seed(seed)
            self.action_space.seed(seed)

    # ------------------------------------------------------------------ gymnasium API
    def reset(self, *, seed: int | Sequence[int] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Start every environment's episode; ``seed``: int s (env i gets s + i), a sequence
        of B ints, or None (keep drawing from each environment's RandomState);
        ``options={"reset_mask": (B,) bool}`` resets only those environments."""
        if self.closed:
            raise StateError("the environment is closed")
        B = self.num_envs
        if seed is not None:
            if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
                seeds = [check_int("seed", seed, low=0, high=MAX_SEED + 1 - B) + i for i in range(B)]
            elif isinstance(seed, (list, tuple, np.ndarray)) and len(seed) == B:
                seeds = [check_int(f"seed[{i}]", s, low=0, high=MAX_SEED) for i, s in enumerate(seed)]
            else:
                raise ParameterError(f"seed must be an integer >= 0, a sequence of {B} of them "
                                     f"or None, got {seed!r}")
        else:
            seeds = None
        ids = np.arange(B)
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if options:
            raise ParameterError(f"unknown reset options {sorted(options)}; valid: reset_mask")
        if mask is not None:
            mask = np.asarray(mask)
            if mask.shape != (B,) or mask.dtype != bool:
                raise ParameterError(f"reset_mask must be {B} booleans, got {mask!r}")
            if not self._ready and not mask.all():
                raise StateError("the first reset must reset every env")
            ids = np.flatnonzero(mask)
        if seeds is not None:
            # gymnasium's VectorEnv.reset(seed) seeds its own generator too (np_random_seed)
            self._np_random, self._np_random_seed = gymnasium.utils.seeding.np_random(seeds[0])
            for i in ids.tolist():
                self._tasks[i].random.seed(seeds[i])
        self._reset_envs(ids)
        self._ready = True
        return self._observe(), {"status": self._status.copy()}

    def step(self, actions) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        """One control step (2 ms; 10 ms in swing_grasp_rl) of every environment; see the module docstring."""
        if self.closed:
            raise StateError("the environment is closed")
        if not self._ready:
            raise StateError("call reset() before step()")
        if self._kernel is not None and not self._needs_reset.all():
            return self._step_c(actions)
        a = self._check_actions(actions)
        B = self.num_envs
        if self._needs_reset.any():
            resetting = self._needs_reset.copy()
            self._reset_envs(np.flatnonzero(resetting))
            stepping = ~resetting
            ids = np.flatnonzero(stepping)
            self._ctrl[ids] = np.clip(a[ids], -1.0, 1.0) * self._ctrl_max
        else:
            stepping = np.ones(B, dtype=bool)
            ids = None
            # clipped to [-1, 1] (minimum/maximum: np.clip's exact values, without its wrapper)
            clipped = np.maximum(a, -1.0, out=self._action)
            np.multiply(np.minimum(clipped, 1.0, out=clipped), self._ctrl_max, out=self._ctrl)
        rewards = np.zeros(B)
        terminated = np.zeros(B, dtype=bool)
        truncated = np.zeros(B, dtype=bool)
        if ids is None or ids.size:
            with _PROFILER_OFF:
                saved, warnings = self._saved, self._saved_warnings
                for _ in range(self._sub_steps):
                    np.copyto(saved, self._state)
                    np.copyto(warnings, self._warning_number)
                    self._contact_free_step(ids, stepping, saved)
                    self._detect(stepping, saved, warnings)
            obs = self._observe()
            ended = (self._status != _RUNNING) & (self._status != _TIME_LIMIT)
            if ids is None:  # every env stepped
                rewards = self._rewards()
                self._steps += 1
                truncated = self._steps >= self._step_limit
                terminated = ended & ~truncated
            else:
                rewards[stepping] = self._rewards()[stepping]
                self._steps[stepping] += 1
                truncated = stepping & (self._steps >= self._step_limit)
                terminated = stepping & ~truncated & ended
            np.logical_or(terminated, truncated, out=self._needs_reset)  # in place: the C kernel holds it
        else:  # every env reset
            obs = self._observe()
        return obs, rewards, terminated, truncated, {"status": self._status.copy()}

    def _step_c(self, actions) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        """:meth:`step` with its bookkeeping in C (:mod:`.vector_kernel`) where at least one env
        steps: the same transitions as the numpy path (tests/test_vector.py)."""
        k = self._kernel
        a = self._as_actions(actions)
        stepping = ids = st8 = None
        if self._needs_reset.any():  # every action checked before anything changes, as in numpy
            a = self._check_actions(a)
            resetting = self._needs_reset.copy()
            self._reset_envs(np.flatnonzero(resetting))
            stepping = ~resetting
            ids = np.flatnonzero(stepping)
            st8 = stepping.view(np.uint8)
        if k.actions(a, st8) >= 0:
            self._check_actions(a)  # raises, naming the env
        n_sub = self._sub_steps
        with _PROFILER_OFF:
            for sub in range(n_sub):
                k.prepare(st8)
                self._batch.step(ids, stage=self._step_stage)
                fused = k.observes and sub == n_sub - 1  # observe in the same pass (the last substep)
                again, n_free, detected = k.post(fused, st8)
                if again.size:  # the bound assumed too little acceleration: step again with contacts
                    self._state[again] = self._saved[again]
                    self._batch.step(again, stage=self._step_stage)
                    self.redone_steps += int(again.size)
                    detected, fused = k.detect(st8), False
                self.contact_free_steps += n_free
                if self._apply_detected(stepping, *detected):  # a state was restored
                    fused = False
        if fused:
            obs = k.copy_observation()
        else:
            obs = k.observe() if k.observes else self._observe()
        rewards = np.exp(k.reward_arg()) if k.rewards else self._rewards()
        if stepping is not None:
            rewards[~stepping] = 0.0  # the envs that reset: reward 0
        terminated, truncated = k.end(st8)
        return obs, rewards, terminated, truncated, {"status": self._status.copy()}

    def _apply_detected(self, stepping: np.ndarray | None, diverged, touching, release, ambiguous,
                        late) -> bool:
        """:meth:`_detect` from the flags of :meth:`.vector_kernel.VectorKernel.detect`:
        divergence, contacts, the release and touches handled as there. Returns whether a
        diverged env's state was restored."""
        if diverged.size:
            self._diverge(diverged, self._saved, self._saved_warnings)
        t = self._time
        contacts = {int(i): self._contacts(int(i)) for i in touching.tolist()}
        if ambiguous.size:  # within the margin of the release distance: numpy's exact test
            rear = self._xpos[ambiguous, self._rear_body, ::2] - self._hand_xz()[ambiguous]
            release = np.sort(np.concatenate([release, ambiguous[self._norm(rear) > RELEASE_DISTANCE]]))
        if contacts and release.size:
            keep = [i for i in release.tolist()
                    if not any(c.part in _LINK2 and c.bar == _REAR for c in contacts.get(i, ()))]
            release = np.array(keep, dtype=np.int64)
        if release.size:
            self._release(release)
        for i, cs in contacts.items():
            self._touch(i, cs)
        if late:
            live = (self._status == _RUNNING) if stepping is None else stepping & (self._status == _RUNNING)
            self._status[live & (t >= self._late_time_s)] = _TIME_LIMIT
        return bool(diverged.size)

    def close(self, **kwargs) -> None:
        self._kernel = None  # it points into the batch's memory
        self._batch = None
        self.closed = True

    # ------------------------------------------------------------------ extra queries
    @property
    def released(self) -> np.ndarray:
        """Whether each environment's hand has let go of bar_rear (and closed again)."""
        return self._released.copy()

    @property
    def release_time_s(self) -> np.ndarray:
        """Each environment's release time in s (NaN before the release)."""
        return self._release_time.copy()

    @property
    def rejected_touches(self) -> np.ndarray:
        """Touches of bar_target without a grasp in each environment's episode so far."""
        return self._rejected.copy()

    @property
    def bound_backend(self) -> str:
        """Where the per-step bookkeeping (the contact-free bound among it) runs: ``"c"``
        (:mod:`.vector_kernel`, compiled once where a C compiler is found) or ``"numpy"``; the
        transitions are the same either way."""
        return "numpy" if self._kernel is None else "c"

    def state(self, env: int) -> np.ndarray:
        """Environment ``env``'s MuJoCo mjSTATE_INTEGRATION state (a copy)."""
        check_int("env", env, low=0, high=self.num_envs - 1)
        return self._state[env].copy()

    # ------------------------------------------------------------------ internals
    def _as_actions(self, actions) -> np.ndarray:
        """The actions as a (B, 2) float64 array, else ParameterError naming the shape."""
        try:
            a = np.asarray(actions, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ParameterError(f"actions must be numbers of shape ({self.num_envs}, 2), "
                                 f"got {actions!r}") from exc
        if a.shape != (self.num_envs, 2):
            raise ParameterError(f"actions must have shape ({self.num_envs}, 2) "
                                 f"(shoulder2_motor, shoulder1_motor per env), got shape {a.shape}")
        return a

    def _check_actions(self, actions) -> np.ndarray:
        a = self._as_actions(actions)
        if not np.isfinite(a).all():
            envs = np.flatnonzero(~np.isfinite(a).all(axis=1))
            more = f" (and {envs.size - 1} more envs)" if envs.size > 1 else ""
            raise ParameterError(f"action of env {envs[0]} is not finite: {a[envs[0]].tolist()}{more}")
        return a

    def _reset_envs(self, ids: np.ndarray) -> None:
        """Each env's task draws its start on the scratch Physics; the state goes to the batch.

        dm_control's ``env.reset()`` runs ``initialize_episode`` inside ``reset_context()``:
        ``mj_resetData`` and an ``mj_forward`` before it, another ``mj_forward`` after. Neither
        forward writes the integration state (they compute derived fields, which the batch
        computes again at the copied state), and ``initialize_episode`` computes the kinematics
        and collisions it reads itself, so the scratch Physics gets ``mj_resetData`` alone:
        the same state rows (tests/test_vector.py) for about half the time."""
        ps, tasks, pm, pd = self._physics, self._tasks, self._pm, self._pd
        row = np.empty(self._state.shape[1])
        hand = ps.hand2
        for i in ids.tolist():
            # the task's penetration check closes the hand itself (SwingGrasp.initialize_episode)
            mujoco.mj_resetData(pm, pd)
            ps.divergence = None  # as Physics.reset
            tasks[i].initialize_episode(ps)
            mujoco.mj_getState(pm, pd, row, _STATE_SPEC)
            self._state[i] = row
            self._hand_open[i] = hand.is_open
        self._set_hand(ids)
        # mj_resetData zeroes the warning counters at the task's every reset: so here, or a
        # diverged env's counter (MuJoCo's own reset leaves it at 1) hides its next divergence
        self._batch.warning[ids] = 0
        self._status[ids] = _RUNNING
        self._released[ids] = False
        self._release_time[ids] = np.nan
        self._rejected[ids] = 0
        self._steps[ids] = 0
        self._needs_reset[ids] = False
        self._clear_left[ids] = 0
        for i in ids.tolist():
            self.divergence_messages.pop(i, None)
        self._batch.forward(ids, stage=_STAGE_VEL)

    def _contact_free_step(self, ids, stepping: np.ndarray, saved: np.ndarray) -> None:
        """Batch.step, the contact and constraint stages off where they produce nothing: an
        env's bound (:meth:`_ContactFreeSteps.clear_steps`) is computed when its previous
        one has run out, and holds for that many steps."""
        cf, left, flags = self._contact_free, self._clear_left, self._flags
        due = left == 0
        if ids is not None:
            due &= stepping
        d = np.flatnonzero(due)
        if d.size == left.size:
            left[:] = cf.clear_steps(self._geom_xpos, self._geom_xmat, self._qvel,
                                     self._hand_open)
        elif d.size:
            left[d] = cf.clear_steps(self._geom_xpos, self._geom_xmat, self._qvel,
                                     self._hand_open, d)
        free = left > 0
        free &= self._eq_active[:, self._eq_grasp] == 0
        if ids is not None:
            free &= stepping
        np.copyto(flags, self._free_flags, where=free)
        self._batch.step(ids, stage=self._step_stage)
        # the bound's check (cf.held): no joint velocity changed by more than h * QDD_MAX (the
        # bound covers all the dofs: the largest change, NaN where the state is)
        dq = np.subtract(self._qvel, self._saved_qvel, out=self._dqvel)
        held = np.abs(dq, out=dq).max(axis=1) <= self._dqvel_max
        if not held.all() and (redo := free & ~held).any():
            # the bound assumed too little acceleration: step again with contacts
            again = np.flatnonzero(redo)
            self._state[again] = saved[again]
            flags[again] = self._base_flags
            self._batch.step(again, stage=self._step_stage)
            self.redone_steps += int(again.size)
            free &= ~redo
            left[again] = 0
        left -= free
        flags[:] = self._base_flags
        self.contact_free_steps += int(np.count_nonzero(free))

    def _set_hand(self, ids: np.ndarray) -> None:
        """The batch's collision filters of link 2 for envs ``ids`` from their hand state,
        as the task's ``Physics.hand2``: an open hand collides with nothing."""
        rows = np.ix_(ids, self._link2_geoms)
        closed = ~self._hand_open[ids, None]
        self._contype[rows] = closed * self._link2_closed[0]
        self._conaffinity[rows] = closed * self._link2_closed[1]

    def _set_scratch_hand(self, open_: bool) -> None:
        """Open or close hand 2 on the scratch Physics (the task's own Hand)."""
        if open_:
            self._physics.hand2.open()
        else:
            self._physics.hand2.close()

    def _hand_xz(self) -> np.ndarray:
        return self._site_xpos[:, self._hand_site, ::2]

    def _hand_to_target(self) -> np.ndarray:
        return self._xpos[:, self._target_body, ::2] - self._hand_xz()

    def _hand_velocity(self, rows: slice = slice(None)) -> np.ndarray:
        """(n, 2): hook2_tip's velocity (x, z) in m/s of the envs ``rows`` (default all) at the
        current state (:class:`_HandVelocity` or the sensor, as :attr:`hand_velocity_source`
        says)."""
        if self.hand_velocity_source == "computed":
            return self._hand_vel.compute(self._cdof[rows], self._qvel[rows], self._site_xpos[rows],
                                          self._subtree_com[rows])
        return self._sensordata[rows][:, self._hand_velocity_cols]

    @staticmethod
    def _norm(v: np.ndarray) -> np.ndarray:
        """Row norms of (n, 2) vectors, bit-identical to ``math.sqrt(v.dot(v))`` per row."""
        return np.sqrt(np.vecdot(v, v))

    def _contacts(self, i: int) -> tuple:
        """Env i's bar contacts at its state and hand: MuJoCo's collision on the scratch data."""
        self._set_scratch_hand(bool(self._hand_open[i]))
        mujoco.mj_setState(self._pm, self._pd, self._state[i], _STATE_SPEC)
        mujoco.mj_kinematics(self._pm, self._pd)
        mujoco.mj_collision(self._pm, self._pd)
        return self._physics.bar_contacts()

    def _diverge(self, div: np.ndarray, saved: np.ndarray, warnings: np.ndarray) -> None:
        """The envs ``div`` diverged in this step: back to their state before it, status
        diverged, MuJoCo's warnings that rose worded as the task's."""
        self._state[div] = saved[div]  # whole rows: MuJoCo's reset on a bad state clears ctrl too
        self._batch.forward(div, stage=_STAGE_VEL)
        self._status[div] = _DIVERGED
        self._clear_left[div] = 0
        for i in div.tolist():
            names = np.compress(self._warning_number[i] > warnings[i], _WARNING_NAMES)
            self.divergence_messages[i] = _INVALID_PHYSICS_STATE.format(warning_names=", ".join(names))

    def _detect(self, stepping: np.ndarray, saved: np.ndarray, warnings: np.ndarray) -> None:
        """The task's ``_detect`` (after_step) for every stepped env still running."""
        live = stepping & (self._status == _RUNNING)
        rose = self._warning_number > warnings
        if rose.any() and (diverged := live & rose.any(axis=1)).any():
            self._diverge(np.flatnonzero(diverged), saved, warnings)
            live &= ~diverged
        t = self._time
        contacts = {}
        if self._ncon.any():
            touching = np.flatnonzero(live & (self._ncon > 0))
            contacts = {int(i): self._contacts(int(i)) for i in touching}
        # release: hook2_tip beyond RELEASE_DISTANCE of bar_rear's axis, link 2 off the bar
        release = live & ~self._released
        if release.any():
            rear = self._xpos[:, self._rear_body, ::2] - self._hand_xz()
            release &= self._norm(rear) > RELEASE_DISTANCE
        for i, cs in contacts.items():
            if release[i] and any(c.part in _LINK2 and c.bar == _REAR for c in cs):
                release[i] = False
        if release.any():
            self._release(np.flatnonzero(release))
        for i, cs in contacts.items():
            self._touch(i, cs)
        late = t >= self._late_time_s
        if late.any():
            self._status[live & (self._status == _RUNNING) & late] = _TIME_LIMIT

    def _release(self, ids: np.ndarray) -> None:
        """The envs ``ids`` let go of bar_rear now: the hook closes again, ready to catch
        bar_target, and collides, so their contact-free bounds are computed anew."""
        self._released[ids] = True
        self._release_time[ids] = self._time[ids]
        self._hand_open[ids] = False
        self._set_hand(ids)
        self._clear_left[ids] = 0

    def _touch(self, i: int, contacts) -> None:
        """The task's loop over env i's bar contacts (after the release update)."""
        released = bool(self._released[i])
        grasp = False
        for c in contacts:
            if c.bar == _REAR and c.part in _LINK2 and not released:
                continue  # link 2 still on the bar it starts from
            if c.part != _HAND:
                self._status[i] = _OTHER_PART
                return
            if c.bar == _PIVOT or (c.bar == _REAR and released):
                self._status[i] = _WRONG_BAR
                return
            if c.bar == _TARGET:
                grasp = True
        if grasp:
            distance = float(self._norm(self._hand_to_target()[i:i + 1])[0])
            speed = float(self._norm(self._hand_velocity(slice(i, i + 1)))[0])
            if distance > self.capture_radius_m or speed > self.max_grasp_speed_mps:
                self._rejected[i] += 1
            else:
                self._status[i] = _GRASPED
                self._eq_active[i, self._eq_grasp] = 1.0  # the grasp equality holds the hook

    def _rewards(self) -> np.ndarray:
        """The task's get_reward per env: 1 on the grasp, else the Gaussian tolerance (at the
        state :meth:`_observe` last read: its float64 hand_to_target and hand_velocity)."""
        obs = self._obs64
        distance = self._norm(obs[:, 9:11])
        if self.task_name == "swing_grasp_rl":
            return shaped_reward(distance, self._norm(obs[:, 11:13]),
                                 self._status == _GRASPED, self.time_limit_s - self._time,
                                 reward_margin_m=self._reward_margin,
                                 max_grasp_speed_mps=self.max_grasp_speed_mps)
        x = distance / self._reward_margin
        x *= _GAUSSIAN_SCALE
        # x ** 2 of a numpy scalar is C pow(x, 2), which differs from x * x in the last bit
        # for about 1 value in 2000: np.float_power calls that C function per element (as
        # math.pow does), np.power(x, 2.0) squares
        reward = np.float_power(x, 2.0, out=x)
        reward *= -0.5
        np.exp(reward, out=reward)
        np.copyto(reward, 1.0, where=(distance == 0.0) | (self._status == _GRASPED))
        return reward

    def _observe(self) -> np.ndarray:
        """The (B, 14) float32 observations at the current state, from a float64 buffer
        (which :meth:`_rewards` reads)."""
        obs = self._obs64
        g = self._state[:, self._obs_cols]  # theta1..3, their velocities, the time
        np.sin(g[:, 0:3], out=obs[:, 0:3])
        np.cos(g[:, 0:3], out=obs[:, 3:6])
        obs[:, 6:9] = g[:, 3:6]
        np.subtract(self._xpos[:, self._target_body, ::2], self._hand_xz(), out=obs[:, 9:11])
        obs[:, 11:13] = self._hand_velocity()
        np.subtract(self.time_limit_s, g[:, 6], out=obs[:, 13])
        return obs.astype(np.float32)


def make(task: str = "swing_grasp", num_envs: int = 1, seed: int | None = None,
         nthread: int | None = None, **task_kwargs) -> BrachiationVectorEnv:
    """``num_envs`` environments of ``task`` stepped together; env i reproduces
    ``suite.load("brachiation", task, task_kwargs={"random": seed + i, **task_kwargs})``."""
    return BrachiationVectorEnv(task, num_envs=num_envs, seed=seed, nthread=nthread, **task_kwargs)


__all__ = ["OBSERVATION_LAYOUT", "OBSERVATION_SIZE", "STATUSES", "TASKS", "BrachiationVectorEnv",
           "make"]
