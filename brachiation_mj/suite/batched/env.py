"""The batched swing_grasp environment: :class:`BrachiationVectorEnv` and :func:`make`.

B episodes of a dm_control swing_grasp task stepped together by one
:class:`mujoco.batch.Batch`, as a :class:`gymnasium.vector.VectorEnv`; the package docstring
(:mod:`brachiation_mj.suite.batched`) says how each transition equals the task's. This module
holds the env's life cycle: its construction, reset, step (numpy, or the C kernel's
bookkeeping with the same transitions), the detection of divergence, contacts, the release,
touches and the time limit, the observations and the rewards. The rules it applies live in
:mod:`.grasp`, the contact-free bound in :mod:`.contact_bound`, the hand velocity in
:mod:`.hand_velocity`, the arrays it steps in :mod:`.buffers`. It is over 500 lines because
the step, its numpy specification and the kernel's calls share every buffer and must be read
side by side to see that they give the same transitions.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import gymnasium
import mujoco
import mujoco.batch
import numpy as np
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from brachiation_mj.checks import MAX_SEED, check_choice, check_int
from brachiation_mj.errors import ParameterError, StateError
from brachiation_mj.mjcf import conventions as bm_model
from brachiation_mj.suite import task_defaults
from brachiation_mj.suite.batched import grasp, kernel
from brachiation_mj.suite.batched.buffers import BatchBuffers, BatchLayout, state_offset
from brachiation_mj.suite.batched.contact_bound import ContactFreeSteps
from brachiation_mj.suite.batched.grasp import (
    DIVERGED_CODE,
    GRASP_EQUALITY,
    GRASPED_CODE,
    LINK2_GEOMS,
    RELEASE_DISTANCE,
    RUNNING_CODE,
    TIME_LIMIT_CODE,
    TOUCHES_TARGET,
)
from brachiation_mj.suite.batched.hand_velocity import HandVelocity, hand_velocity_exact
from brachiation_mj.suite.batched.model import HAND_VELOCITY_SENSOR, STATE_SPEC, batch_model
from brachiation_mj.suite.batched.profiler import PROFILER_OFF
from brachiation_mj.suite.physics import INVALID_PHYSICS_STATE, WARNING_NAMES, Physics
from brachiation_mj.suite.reward import GAUSSIAN_SCALE
from brachiation_mj.suite.swing import (
    REAR_BAR,
    SUITE,
    TARGET_BAR,
    SwingGrasp,
    SwingTaskOptions,
    get_model_and_assets,
)
from brachiation_mj.suite.swing_rl import SUB_STEPS, SwingGraspRL, shaped_reward

#: Tasks available batched.
TASKS: tuple[str, ...] = ("swing_grasp", "swing_grasp_exact", "swing_grasp_rl")
#: Tasks with several physics steps per action (swing_rl: detection after each, reward once).
_SUB_STEPS = {"swing_grasp_rl": SUB_STEPS}
#: The flat observation: (key of the task's observation dict, width), in order.
OBSERVATION_LAYOUT: tuple[tuple[str, int], ...] = (
    ("orientations", 6),
    ("velocity", 3),
    ("hand_to_target", 2),
    ("hand_velocity", 2),
    ("time_remaining", 1),
)
OBSERVATION_SIZE: int = sum(n for _, n in OBSERVATION_LAYOUT)
_STAGE_VEL = mujoco.mjtStage.mjSTAGE_VEL.value
_STAGE_POS = mujoco.mjtStage.mjSTAGE_POS.value
#: Noise half-widths (rad, rad/s) of the tasks without noise arguments (their factories pass 0).
_NO_NOISE = {"angle_noise": 0.0, "velocity_noise": 0.0}


def row_norms(v: np.ndarray) -> np.ndarray:
    """Row norms of (n, 2) vectors, bit-identical to the task's ``math.sqrt(v.dot(v))`` per row
    (``np.vecdot`` is numpy's dot kernel, as ``v.dot(v)``)."""
    return np.sqrt(np.vecdot(v, v))


def _task_parameters(task: str, task_kwargs: dict[str, Any]) -> dict[str, Any]:
    """SwingGrasp's options for ``task`` with ``task_kwargs``: defaults from the factory."""
    defaults = task_defaults(SUITE[task])
    valid = [p for p in defaults if p != "random"]
    unknown = sorted(set(task_kwargs) - set(valid))
    if unknown:
        raise ParameterError(f"unknown task_kwargs {unknown} for {task}; valid: {', '.join(valid)}")
    out = {name: defaults[name] for name in valid}
    out.update(task_kwargs)
    for name, value in _NO_NOISE.items():
        out.setdefault(name, value)
    return out


class BrachiationVectorEnv(gymnasium.vector.VectorEnv):
    """B environments of a swing_grasp task stepped together (see :mod:`brachiation_mj.suite.batched`)."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        task: str = "swing_grasp",
        num_envs: int = 1,
        seed: int | None = None,
        nthread: int | None = None,
        use_kernel: bool | None = None,
        **task_kwargs,
    ):
        """``task``: one of :data:`TASKS`; ``num_envs`` >= 1; ``seed``: integer >= 0 or None;
        ``nthread``: threads of the batch (default: the CPUs, at most ``num_envs``);
        ``use_kernel``: the per-step bookkeeping in the built C kernel (True: StateError if it
        is not built), in numpy (False), or in C where the kernel is built (None: see
        :attr:`backend`); ``task_kwargs``: the task factory's (time_limit in s, capture_radius
        in m, ...)."""
        check_choice("task", task, TASKS)
        self.num_envs = check_int("num_envs", num_envs, low=1)
        if seed is not None:
            check_int("seed", seed, low=0, high=MAX_SEED + 1 - self.num_envs)
        if nthread is None:
            nthread = min(self.num_envs, os.cpu_count() or 1)
        nthread = check_int("nthread", nthread, low=1)
        if use_kernel not in (None, True, False):
            raise ParameterError(f"use_kernel must be True, False or None, got {use_kernel!r}")
        if use_kernel and not kernel.available():
            raise StateError(f"use_kernel=True but {kernel.unavailable_reason()}")
        self.task_name = task
        p = _task_parameters(task, task_kwargs)
        for name, default in (("randomize", None), ("params", None), ("max_attempts", 1)):
            if p.get(name, default) != default:
                raise ParameterError(
                    f"{name}={p[name]!r} is not supported by the batched environment yet; "
                    f"use suite.load(..., task_kwargs={{{name!r}: ...}})"
                )
        self._sub_steps = _SUB_STEPS.get(task, 1)
        task_class = SwingGraspRL if task == "swing_grasp_rl" else SwingGrasp
        self._tasks = [
            task_class(
                SwingTaskOptions(
                    capture_radius=p["capture_radius"],
                    max_grasp_speed=p["max_grasp_speed"],
                    angle_noise=p["angle_noise"],
                    velocity_noise=p["velocity_noise"],
                ),
                time_limit=p["time_limit"],
                random=None if seed is None else seed + i,
            )
            for i in range(self.num_envs)
        ]
        first = self._tasks[0]
        self.time_limit_s: float = first.time_limit
        self.capture_radius_m: float = first.capture_radius
        self.max_grasp_speed_mps: float = first.max_grasp_speed

        # the scratch Physics: resets (the task's initialize_episode) and contact lists
        self._physics = Physics.from_xml_string(*get_model_and_assets())
        ps = self._physics
        self._pm, self._pd = ps.model.ptr, ps.data.ptr
        model = batch_model()
        if mujoco.mj_stateSize(model, STATE_SPEC) != mujoco.mj_stateSize(self._pm, STATE_SPEC):
            raise StateError("the batch model's state differs from the task's")  # pragma: no cover
        dt = float(model.opt.timestep)
        #: The :class:`mujoco.batch.Batch` that steps the B simulations (its state rows are
        #: :attr:`buffers`' ``state``; ``batch.forward`` recomputes the fields after writing them).
        self.batch = mujoco.batch.Batch(model, self.num_envs, nthread)
        #: Every array the step reads and writes (:class:`.buffers.BatchBuffers`).
        self.buffers = bf = BatchBuffers.bind(self.batch, OBSERVATION_SIZE)
        # hook2_tip's velocity: computed from the position stage where that is exact (the step
        # then stops at mjSTAGE_POS), else the sensor after the velocity stage
        hand = HandVelocity(model)
        #: hook2_tip's velocity from position-stage fields (:class:`.hand_velocity.HandVelocity`),
        #: or None where the step computes the velocity stage and reads the sensor instead.
        self.computed_hand_velocity: HandVelocity | None = hand if hand_velocity_exact(model) else None
        link2 = np.array([model.geom(n).id for n in LINK2_GEOMS], dtype=np.int64)
        #: The contact-free bound (:class:`.contact_bound.ContactFreeSteps`).
        self.bound = ContactFreeSteps(model, link2)
        if sorted(self.bound.dofs.tolist()) != list(range(model.nv)):
            raise StateError("the bound's joints are not the model's dofs")  # pragma: no cover
        qpos_at, qvel_at = state_offset(bf.state, bf.qpos), state_offset(bf.state, bf.qvel)
        joint_ids = np.array([model.joint(n).qposadr[0] for n in bm_model.JOINTS])
        dof_ids = np.array([model.joint(n).dofadr[0] for n in bm_model.JOINTS])
        adr = int(model.sensor(HAND_VELOCITY_SENSOR).adr[0])
        base_flags = int(model.opt.disableflags)
        #: Indices and constants of the step (:class:`.buffers.BatchLayout`).
        self.layout = BatchLayout(
            hand_site=model.site("hook2_tip").id,
            target_body=model.body(TARGET_BAR).id,
            rear_body=model.body(REAR_BAR).id,
            eq_grasp=model.equality(GRASP_EQUALITY).id,
            link2_geoms=link2,
            # the closed hand's collision filters (the model's), restored at the release
            link2_closed_contype=model.geom_contype[link2].astype(np.int32),
            link2_closed_conaffinity=model.geom_conaffinity[link2].astype(np.int32),
            ctrl_max=model.actuator_ctrlrange[:, 1].copy(),
            base_flags=base_flags,
            free_flags=base_flags | int(ContactFreeSteps.FLAGS),
            obs_cols=np.concatenate(
                [qpos_at + joint_ids, qvel_at + dof_ids, [state_offset(bf.state, bf.time[:, None])]]
            ),
            qvel_col=qvel_at,
            hand_velocity_cols=np.array([adr, adr + 2]),  # (x, z)
            step_stage=_STAGE_POS if self.computed_hand_velocity is not None else _STAGE_VEL,
            # dm_control's control.Environment: one physics step per action (control timestep DT)
            step_limit=self.time_limit_s / (dt * self._sub_steps),
            late_time_s=self.time_limit_s - 0.5 * dt,
            time_limit_s=self.time_limit_s,
            release_distance_m=RELEASE_DISTANCE,
            reward_margin_m=first.reward_margin,  # m, the Gaussian's margin (the task's)
            gaussian_scale=float(GAUSSIAN_SCALE),
            dqvel_max=self.bound.h * ContactFreeSteps.QDD_MAX,
            gaussian_reward=task != "swing_grasp_rl",
        )
        #: Env steps taken with the contact and constraint stages off (see ContactFreeSteps).
        self.contact_free_steps = 0
        #: Contact-free env steps taken again with contacts: the bound's acceleration check failed.
        self.redone_steps = 0
        self._ready = False
        #: MuJoCo's warnings, worded as the task's, of the envs that diverged (by env index).
        self.divergence_messages: dict[int, str] = {}
        # the per-step bookkeeping in C where the kernel is built (or asked for), else numpy
        self._kernel: kernel.VectorKernel | None = None
        if use_kernel or (use_kernel is None and kernel.available()):
            self._kernel = kernel.VectorKernel(bf, self.layout, self.bound, self.computed_hand_velocity)

        B = self.num_envs
        self.single_observation_space = gymnasium.spaces.Box(
            -np.inf, np.inf, shape=(OBSERVATION_SIZE,), dtype=np.float32
        )
        self.single_action_space = gymnasium.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, B)
        self.action_space = batch_space(self.single_action_space, B)
        if seed is not None:
            self.single_action_space.seed(seed)
            self.action_space.seed(seed)

    # ------------------------------------------------------------------ gymnasium API
    def reset(
        self, *, seed: int | Sequence[int] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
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
                raise ParameterError(f"seed must be an integer >= 0, a sequence of {B} of them or None, got {seed!r}")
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
        return self.observe(), {"status": self.buffers.status.copy()}

    def step(self, actions) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        """One control step (2 ms; 10 ms in swing_grasp_rl) of every environment; see the package docstring."""
        if self.closed:
            raise StateError("the environment is closed")
        if not self._ready:
            raise StateError("call reset() before step()")
        bf, lay = self.buffers, self.layout
        if self._kernel is not None and not bf.needs_reset.all():
            return self._step_c(actions)
        a = self._check_actions(actions)
        B = self.num_envs
        if bf.needs_reset.any():
            resetting = bf.needs_reset.copy()
            self._reset_envs(np.flatnonzero(resetting))
            stepping = ~resetting
            ids = np.flatnonzero(stepping)
            bf.ctrl[ids] = np.clip(a[ids], -1.0, 1.0) * lay.ctrl_max
        else:
            stepping = np.ones(B, dtype=bool)
            ids = None
            # clipped to [-1, 1] (minimum/maximum: np.clip's exact values, without its wrapper)
            clipped = np.maximum(a, -1.0, out=bf.action)
            np.multiply(np.minimum(clipped, 1.0, out=clipped), lay.ctrl_max, out=bf.ctrl)
        rewards = np.zeros(B)
        terminated = np.zeros(B, dtype=bool)
        truncated = np.zeros(B, dtype=bool)
        if ids is None or ids.size:
            with PROFILER_OFF:
                for _ in range(self._sub_steps):
                    np.copyto(bf.saved, bf.state)
                    np.copyto(bf.saved_warnings, bf.warning_number)
                    self._contact_free_step(ids, stepping)
                    self._detect(stepping)
            obs = self.observe()
            status = bf.status
            ended = (status != RUNNING_CODE) & (status != TIME_LIMIT_CODE)
            if ids is None:  # every env stepped
                rewards = self.rewards()
                bf.steps[:] += 1
                truncated = bf.steps >= lay.step_limit
                terminated = ended & ~truncated
            else:
                rewards[stepping] = self.rewards()[stepping]
                bf.steps[stepping] += 1
                truncated = stepping & (bf.steps >= lay.step_limit)
                terminated = stepping & ~truncated & ended
            np.logical_or(terminated, truncated, out=bf.needs_reset)  # in place: the C kernel holds it
        else:  # every env reset
            obs = self.observe()
        return obs, rewards, terminated, truncated, {"status": bf.status.copy()}

    def _step_c(self, actions) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        """:meth:`step` with its bookkeeping in C (:mod:`.kernel`) where at least one env
        steps: the same transitions as the numpy path (tests/suite/batched/test_env.py)."""
        k, bf = self._kernel, self.buffers
        assert k is not None  # step() takes this path only with a kernel
        a = self._as_actions(actions)
        stepping = ids = st8 = None
        if bf.needs_reset.any():  # every action checked before anything changes, as in numpy
            a = self._check_actions(a)
            resetting = bf.needs_reset.copy()
            self._reset_envs(np.flatnonzero(resetting))
            stepping = ~resetting
            ids = np.flatnonzero(stepping)
            st8 = stepping.view(np.uint8)
        if k.actions(a, st8) >= 0:
            self._check_actions(a)  # raises, naming the env
        n_sub, stage = self._sub_steps, self.layout.step_stage
        with PROFILER_OFF:
            for sub in range(n_sub):
                k.prepare(st8)
                self.batch.step(ids, stage=stage)
                fused = k.observes and sub == n_sub - 1  # observe in the same pass (the last substep)
                again, n_free, detected = k.post(fused, st8)
                if again.size:  # the bound assumed too little acceleration: step again with contacts
                    bf.state[again] = bf.saved[again]
                    self.batch.step(again, stage=stage)
                    self.redone_steps += int(again.size)
                    detected, fused = k.detect(st8), False
                self.contact_free_steps += n_free
                if self._apply_detected(stepping, *detected):  # a state was restored
                    fused = False
        if fused:
            obs = k.copy_observation()
        else:
            obs = k.observe() if k.observes else self.observe()
        if k.rewards:
            # the distance in numpy (the task's dot product), the rest of the exponent in C
            rewards = np.exp(k.reward_arg(row_norms(bf.obs64[:, 9:11])))
        else:
            rewards = self.rewards()
        if stepping is not None:
            rewards[~stepping] = 0.0  # the envs that reset: reward 0
        terminated, truncated = k.end(st8)
        return obs, rewards, terminated, truncated, {"status": bf.status.copy()}

    def _apply_detected(self, stepping: np.ndarray | None, diverged, touching, release, ambiguous, late) -> bool:
        """:meth:`_detect` from the flags of :meth:`.kernel.VectorKernel.detect`:
        divergence, contacts, the release and touches handled as there. Returns whether a
        diverged env's state was restored."""
        bf = self.buffers
        if diverged.size:
            self._diverge(diverged)
        t = bf.time
        contacts = {int(i): self._contacts(int(i)) for i in touching.tolist()}
        if ambiguous.size:  # within the margin of the release distance: numpy's exact test
            rear = bf.xpos[ambiguous, self.layout.rear_body, ::2] - self._hand_xz()[ambiguous]
            release = np.sort(np.concatenate([release, ambiguous[row_norms(rear) > RELEASE_DISTANCE]]))
        if contacts and release.size:
            keep = [i for i in release.tolist() if not grasp.holds_rear(contacts.get(i, ()))]
            release = np.array(keep, dtype=np.int64)
        if release.size:
            self._release(release)
        for i, cs in contacts.items():
            self._touch(i, cs)
        if late:
            live = (bf.status == RUNNING_CODE) if stepping is None else stepping & (bf.status == RUNNING_CODE)
            bf.status[live & (t >= self.layout.late_time_s)] = TIME_LIMIT_CODE
        return bool(diverged.size)

    def close(self, **kwargs) -> None:
        """Release the batch and its compiled kernel; the environment cannot step again."""
        self._kernel = None  # it points into the batch's memory
        self.batch = None
        self.closed = True

    # ------------------------------------------------------------------ extra queries
    @property
    def released(self) -> np.ndarray:
        """Whether each environment's hand has let go of bar_rear (and closed again)."""
        return self.buffers.released.copy()

    @property
    def release_time_s(self) -> np.ndarray:
        """Each environment's release time in s (NaN before the release)."""
        return self.buffers.release_time.copy()

    @property
    def rejected_touches(self) -> np.ndarray:
        """Touches of bar_target without a grasp in each environment's episode so far."""
        return self.buffers.rejected.copy()

    @property
    def backend(self) -> str:
        """Where the per-step bookkeeping (the contact-free bound among it) runs: ``"c"`` (the
        kernel built with the package, :mod:`.kernel`) or ``"numpy"`` (the kernel is not built,
        see :func:`.kernel.unavailable_reason`, or ``use_kernel=False``); the transitions are
        the same either way."""
        return "numpy" if self._kernel is None else "c"

    @property
    def kernel(self) -> kernel.VectorKernel | None:
        """The C bookkeeping this env steps with (None on the numpy path)."""
        return self._kernel

    @property
    def hand_velocity_source(self) -> str:
        """Where hook2_tip's velocity comes from: ``"computed"`` (:attr:`computed_hand_velocity`,
        the step stopping at the position stage) or ``"sensor"`` (after the velocity stage)."""
        return "sensor" if self.computed_hand_velocity is None else "computed"

    def state(self, env: int) -> np.ndarray:
        """Environment ``env``'s MuJoCo mjSTATE_INTEGRATION state (a copy)."""
        check_int("env", env, low=0, high=self.num_envs - 1)
        return self.buffers.state[env].copy()

    # ------------------------------------------------------------------ the numpy specification
    def hand_velocity(self, rows: slice = slice(None)) -> np.ndarray:
        """(n, 2): hook2_tip's velocity (x, z) in m/s of the envs ``rows`` (default all) at the
        current state (:attr:`computed_hand_velocity` or the sensor, as
        :attr:`hand_velocity_source` says)."""
        bf, hv = self.buffers, self.computed_hand_velocity
        if hv is not None:
            return hv.compute(bf.cdof[rows], bf.qvel[rows], bf.site_xpos[rows], bf.subtree_com[rows])
        return bf.sensordata[rows][:, self.layout.hand_velocity_cols]

    def rewards(self) -> np.ndarray:
        """The task's get_reward per env, in numpy: 1 on the grasp, else the Gaussian tolerance
        (at the state :meth:`observe` last read: its float64 hand_to_target and hand_velocity)."""
        bf, lay = self.buffers, self.layout
        obs = bf.obs64
        distance = row_norms(obs[:, 9:11])
        if not lay.gaussian_reward:
            return shaped_reward(
                distance,
                row_norms(obs[:, 11:13]),
                bf.status == GRASPED_CODE,
                self.time_limit_s - bf.time,
                reward_margin_m=lay.reward_margin_m,
                max_grasp_speed_mps=self.max_grasp_speed_mps,
            )
        x = distance / lay.reward_margin_m
        x *= lay.gaussian_scale
        # x ** 2 of a numpy scalar is C pow(x, 2), which differs from x * x in the last bit
        # for about 1 value in 2000: np.float_power calls that C function per element (as
        # math.pow does), np.power(x, 2.0) squares
        reward = np.float_power(x, 2.0, out=x)
        reward *= -0.5
        np.exp(reward, out=reward)
        np.copyto(reward, 1.0, where=(distance == 0.0) | (bf.status == GRASPED_CODE))
        return reward

    def observe(self) -> np.ndarray:
        """The (B, 14) float32 observations at the current state, in numpy, from the float64
        buffer ``buffers.obs64`` (which :meth:`rewards` reads)."""
        bf, lay = self.buffers, self.layout
        obs = bf.obs64
        g = bf.state[:, lay.obs_cols]  # theta1..3, their velocities, the time
        np.sin(g[:, 0:3], out=obs[:, 0:3])
        np.cos(g[:, 0:3], out=obs[:, 3:6])
        obs[:, 6:9] = g[:, 3:6]
        np.subtract(bf.xpos[:, lay.target_body, ::2], self._hand_xz(), out=obs[:, 9:11])
        obs[:, 11:13] = self.hand_velocity()
        np.subtract(self.time_limit_s, g[:, 6], out=obs[:, 13])
        return obs.astype(np.float32)

    def set_hand_filters(self, ids: np.ndarray) -> None:
        """The batch's collision filters of link 2 for envs ``ids`` from their ``hand_open``
        (:attr:`buffers`), as the task's ``Physics.hand2``: an open hand collides with nothing."""
        bf, lay = self.buffers, self.layout
        rows = np.ix_(ids, lay.link2_geoms)
        closed = ~bf.hand_open[ids, None]
        bf.contype[rows] = closed * lay.link2_closed_contype
        bf.conaffinity[rows] = closed * lay.link2_closed_conaffinity

    # ------------------------------------------------------------------ internals
    def _as_actions(self, actions) -> np.ndarray:
        """The actions as a (B, 2) float64 array, else ParameterError naming the shape."""
        try:
            a = np.asarray(actions, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ParameterError(f"actions must be numbers of shape ({self.num_envs}, 2), got {actions!r}") from exc
        if a.shape != (self.num_envs, 2):
            raise ParameterError(
                f"actions must have shape ({self.num_envs}, 2) "
                f"(shoulder2_motor, shoulder1_motor per env), got shape {a.shape}"
            )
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
        the same state rows (tests/suite/batched/test_env.py) for about half the time."""
        ps, tasks, pm, pd, bf = self._physics, self._tasks, self._pm, self._pd, self.buffers
        row = np.empty(bf.state.shape[1])
        hand = ps.hand2
        for i in ids.tolist():
            # the task's penetration check closes the hand itself (SwingGrasp.initialize_episode)
            mujoco.mj_resetData(pm, pd)
            ps.divergence = None  # as Physics.reset
            tasks[i].initialize_episode(ps)
            mujoco.mj_getState(pm, pd, row, STATE_SPEC)
            bf.state[i] = row
            bf.hand_open[i] = hand.is_open
        self.set_hand_filters(ids)
        # mj_resetData zeroes the warning counters at the task's every reset: so here, or a
        # diverged env's counter (MuJoCo's own reset leaves it at 1) hides its next divergence
        self.batch.warning[ids] = 0
        bf.status[ids] = RUNNING_CODE
        bf.released[ids] = False
        bf.release_time[ids] = np.nan
        bf.rejected[ids] = 0
        bf.steps[ids] = 0
        bf.needs_reset[ids] = False
        bf.clear_left[ids] = 0
        for i in ids.tolist():
            self.divergence_messages.pop(i, None)
        self.batch.forward(ids, stage=_STAGE_VEL)

    def _contact_free_step(self, ids, stepping: np.ndarray) -> None:
        """Batch.step, the contact and constraint stages off where they produce nothing: an
        env's bound (:meth:`.ContactFreeSteps.clear_steps`) is computed when its previous
        one has run out, and holds for that many steps."""
        cf, bf, lay = self.bound, self.buffers, self.layout
        left, flags = bf.clear_left, bf.disable_flags
        due = left == 0
        if ids is not None:
            due &= stepping
        d = np.flatnonzero(due)
        if d.size == left.size:
            left[:] = cf.clear_steps(bf.geom_xpos, bf.geom_xmat, bf.qvel, bf.hand_open)
        elif d.size:
            left[d] = cf.clear_steps(bf.geom_xpos, bf.geom_xmat, bf.qvel, bf.hand_open, d)
        free = left > 0
        free &= bf.eq_active[:, lay.eq_grasp] == 0
        if ids is not None:
            free &= stepping
        np.copyto(flags, lay.free_flags, where=free)
        self.batch.step(ids, stage=lay.step_stage)
        # the bound's check (cf.held): no joint velocity changed by more than h * QDD_MAX (the
        # bound covers all the dofs: the largest change, NaN where the state is)
        dq = np.subtract(bf.qvel, bf.saved_qvel, out=bf.dqvel)
        held = np.abs(dq, out=dq).max(axis=1) <= lay.dqvel_max
        if not held.all() and (redo := free & ~held).any():
            # the bound assumed too little acceleration: step again with contacts
            again = np.flatnonzero(redo)
            bf.state[again] = bf.saved[again]
            flags[again] = lay.base_flags
            self.batch.step(again, stage=lay.step_stage)
            self.redone_steps += int(again.size)
            free &= ~redo
            left[again] = 0
        left -= free
        flags[:] = lay.base_flags
        self.contact_free_steps += int(np.count_nonzero(free))

    def _set_scratch_hand(self, open_: bool) -> None:
        """Open or close hand 2 on the scratch Physics (the task's own Hand)."""
        if open_:
            self._physics.hand2.open()
        else:
            self._physics.hand2.close()

    def _hand_xz(self) -> np.ndarray:
        return self.buffers.site_xpos[:, self.layout.hand_site, ::2]

    def _contacts(self, i: int) -> tuple:
        """Env i's bar contacts at its state and hand: MuJoCo's collision on the scratch data."""
        self._set_scratch_hand(bool(self.buffers.hand_open[i]))
        mujoco.mj_setState(self._pm, self._pd, self.buffers.state[i], STATE_SPEC)
        mujoco.mj_kinematics(self._pm, self._pd)
        mujoco.mj_collision(self._pm, self._pd)
        return self._physics.bar_contacts()

    def _diverge(self, div: np.ndarray) -> None:
        """The envs ``div`` diverged in this substep: back to their state before it, status
        diverged, MuJoCo's warnings that rose worded as the task's."""
        bf = self.buffers
        bf.state[div] = bf.saved[div]  # whole rows: MuJoCo's reset on a bad state clears ctrl too
        self.batch.forward(div, stage=_STAGE_VEL)
        bf.status[div] = DIVERGED_CODE
        bf.clear_left[div] = 0
        for i in div.tolist():
            names = np.compress(bf.warning_number[i] > bf.saved_warnings[i], WARNING_NAMES)
            self.divergence_messages[i] = INVALID_PHYSICS_STATE.format(warning_names=", ".join(names))

    def _detect(self, stepping: np.ndarray) -> None:
        """The task's ``_detect`` (after_step) for every stepped env still running."""
        bf = self.buffers
        live = stepping & (bf.status == RUNNING_CODE)
        rose = bf.warning_number > bf.saved_warnings
        if rose.any() and (diverged := live & rose.any(axis=1)).any():
            self._diverge(np.flatnonzero(diverged))
            live &= ~diverged
        t = bf.time
        contacts = {}
        if bf.ncon.any():
            touching = np.flatnonzero(live & (bf.ncon > 0))
            contacts = {int(i): self._contacts(int(i)) for i in touching}
        # release: hook2_tip beyond RELEASE_DISTANCE of bar_rear's axis, link 2 off the bar
        release = live & ~bf.released
        if release.any():
            rear = bf.xpos[:, self.layout.rear_body, ::2] - self._hand_xz()
            release &= row_norms(rear) > RELEASE_DISTANCE
        for i, cs in contacts.items():
            if release[i] and grasp.holds_rear(cs):
                release[i] = False
        if release.any():
            self._release(np.flatnonzero(release))
        for i, cs in contacts.items():
            self._touch(i, cs)
        late = t >= self.layout.late_time_s
        if late.any():
            bf.status[live & (bf.status == RUNNING_CODE) & late] = TIME_LIMIT_CODE

    def _release(self, ids: np.ndarray) -> None:
        """The envs ``ids`` let go of bar_rear now: the hook closes again, ready to catch
        bar_target, and collides, so their contact-free bounds are computed anew."""
        bf = self.buffers
        bf.released[ids] = True
        bf.release_time[ids] = bf.time[ids]
        bf.hand_open[ids] = False
        self.set_hand_filters(ids)
        bf.clear_left[ids] = 0

    def _touch(self, i: int, contacts) -> None:
        """The task's loop over env i's bar contacts (:func:`.grasp.touch_outcome`), then the
        grasp test of a touch of bar_target: close and slow enough, else a rejected touch."""
        bf = self.buffers
        outcome = grasp.touch_outcome(contacts, bool(bf.released[i]))
        if outcome is None:
            return
        if outcome != TOUCHES_TARGET:
            bf.status[i] = outcome
            return
        distance = float(row_norms(bf.xpos[i : i + 1, self.layout.target_body, ::2] - self._hand_xz()[i : i + 1])[0])
        speed = float(row_norms(self.hand_velocity(slice(i, i + 1)))[0])
        if distance > self.capture_radius_m or speed > self.max_grasp_speed_mps:
            bf.rejected[i] += 1
        else:
            bf.status[i] = GRASPED_CODE
            bf.eq_active[i, self.layout.eq_grasp] = 1.0  # the grasp equality holds the hook


def make(
    task: str = "swing_grasp",
    num_envs: int = 1,
    seed: int | None = None,
    nthread: int | None = None,
    use_kernel: bool | None = None,
    **task_kwargs,
) -> BrachiationVectorEnv:
    """``num_envs`` environments of ``task`` stepped together; env i reproduces
    ``suite.load("brachiation", task, task_kwargs={"random": seed + i, **task_kwargs})``.
    ``use_kernel``: see :class:`BrachiationVectorEnv`."""
    return BrachiationVectorEnv(
        task, num_envs=num_envs, seed=seed, nthread=nthread, use_kernel=use_kernel, **task_kwargs
    )


__all__ = ["OBSERVATION_LAYOUT", "OBSERVATION_SIZE", "TASKS", "BrachiationVectorEnv", "make", "row_norms"]
