"""The batched environment's arrays and constants, shared by its numpy step and the C kernel.

:class:`BatchBuffers` holds every array a step reads or writes: views of the
:class:`mujoco.batch.Batch`'s memory (its bound fields, per-simulation model fields and
warning counters) and the env's own per-env episode and scratch arrays. :class:`BatchLayout`
holds the indices into them and the task's constants. Both are frozen: an array is updated in
place and never replaced, so the addresses the kernel
(:mod:`brachiation_mj.suite.batched.kernel`) takes once stay valid for the env's life.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import mujoco.batch
import numpy as np

from brachiation_mj.errors import StateError


def state_offset(state: np.ndarray, view: np.ndarray) -> int:
    """The column of the (B, nstate) ``state`` rows where a bound view of them starts."""
    start = view.__array_interface__["data"][0] - state.__array_interface__["data"][0]
    if view.strides[0] != state.strides[0] or start % state.strides[1]:
        raise StateError("not a view of the state rows")  # pragma: no cover
    return start // state.strides[1]


@dataclass(frozen=True, eq=False)
class BatchBuffers:
    """The arrays of a batched env of B environments (row i: env i), updated in place.

    The batch's fields, views of its memory: ``state`` (B, nstate) mjSTATE_INTEGRATION rows,
    ``qpos``, ``qvel``, ``ctrl``, ``time``, ``eq_active`` (views into those rows); the position
    stage's ``site_xpos``, ``xpos``, ``geom_xpos``, ``geom_xmat``, ``cdof``, ``subtree_com``,
    ``sensordata`` and ``ncon`` (MuJoCo's count of listed contacts, int32); the per-simulation
    model fields ``contype``, ``conaffinity`` (geom collision filters, int32) and
    ``disable_flags`` (``opt.disableflags``, int32); ``warning_number`` (B, nwarning) int32,
    each warning's counter.

    The episode, per env: ``status`` (int8 code of :data:`.grasp.STATUSES`), ``released`` and
    ``hand_open`` (bool), ``release_time`` (s, NaN before the release), ``rejected`` (touches
    of bar_target without a grasp), ``steps`` (control steps taken, int64), ``needs_reset``
    (bool: the episode ended, the next step resets it), ``clear_left`` (int64: steps its last
    contact-free bound still covers; 0: compute it again).

    A step's scratch: ``obs64`` (B, 14) the observation in float64 (the reward reads it),
    ``saved`` and ``saved_warnings`` (the state and counters before a substep, restored on
    divergence), ``saved_qvel`` (a view of ``saved``'s joint velocities), ``dqvel`` (their
    change), ``action`` (B, 2) the clipped actions.
    """

    state: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    ctrl: np.ndarray
    time: np.ndarray
    eq_active: np.ndarray
    site_xpos: np.ndarray
    xpos: np.ndarray
    geom_xpos: np.ndarray
    geom_xmat: np.ndarray
    cdof: np.ndarray
    subtree_com: np.ndarray
    sensordata: np.ndarray
    ncon: np.ndarray
    contype: np.ndarray
    conaffinity: np.ndarray
    disable_flags: np.ndarray
    warning_number: np.ndarray
    status: np.ndarray
    released: np.ndarray
    hand_open: np.ndarray
    release_time: np.ndarray
    rejected: np.ndarray
    steps: np.ndarray
    needs_reset: np.ndarray
    clear_left: np.ndarray
    obs64: np.ndarray
    saved: np.ndarray
    saved_warnings: np.ndarray
    saved_qvel: np.ndarray
    dqvel: np.ndarray
    action: np.ndarray

    @classmethod
    def bind(cls, batch: mujoco.batch.Batch, observation_size: int) -> BatchBuffers:
        """The buffers of ``batch``: its fields bound, the env's arrays made (a fresh task's
        hand closed, every env running)."""
        b, B = batch, len(batch.state)
        state = b.state
        qvel = b.bind("qvel")
        saved = np.empty_like(state)
        qvel_at = state_offset(state, qvel)
        return cls(
            state=state,
            qpos=b.bind("qpos"),
            qvel=qvel,
            ctrl=b.bind("ctrl"),
            time=b.bind("time"),
            eq_active=b.bind("eq_active"),
            site_xpos=b.bind("site_xpos"),
            xpos=b.bind("xpos"),
            geom_xpos=b.bind("geom_xpos"),
            geom_xmat=b.bind("geom_xmat"),
            cdof=b.bind("cdof"),
            subtree_com=b.bind("subtree_com"),
            sensordata=b.bind("sensordata"),
            ncon=b.bind("ncon"),
            contype=b.expand("geom_contype"),
            conaffinity=b.expand("geom_conaffinity"),
            disable_flags=b.expand("opt.disableflags"),
            warning_number=b.warning[..., 1],  # mjWarningStat (lastinfo, number)
            status=np.zeros(B, dtype=np.int8),
            released=np.zeros(B, dtype=bool),
            hand_open=np.zeros(B, dtype=bool),
            release_time=np.full(B, np.nan),
            rejected=np.zeros(B, dtype=np.int64),
            steps=np.zeros(B, dtype=np.int64),
            needs_reset=np.zeros(B, dtype=bool),
            clear_left=np.zeros(B, dtype=np.int64),
            obs64=np.empty((B, observation_size)),
            saved=saved,
            saved_warnings=np.empty_like(b.warning[..., 1]),
            saved_qvel=saved[:, qvel_at : qvel_at + qvel.shape[1]],
            dqvel=np.empty((B, qvel.shape[1])),
            action=np.empty((B, 2)),
        )


@dataclass(frozen=True, eq=False)
class BatchLayout:
    """Indices into :class:`BatchBuffers` and the task's constants, fixed for an env's life.

    Ids in the batch model: ``hand_site`` (hook2_tip), ``target_body`` and ``rear_body``
    (bar_target, bar_rear), ``eq_grasp`` (the grasp equality), ``link2_geoms`` (int64, the
    geoms the open hand switches off) with their closed hand's filters ``link2_closed_contype``
    and ``link2_closed_conaffinity`` (int32). ``ctrl_max``: the actuators' ctrl bound (V, the
    supply). ``base_flags``, ``free_flags``: ``opt.disableflags`` of a step with and without the
    contact and constraint stages. State columns: ``obs_cols`` (theta1..3, their velocities,
    the time), ``qvel_col`` (the first joint velocity); ``hand_velocity_cols`` (x, z):
    hook2_tip's velocity sensor in ``sensordata``. ``step_stage``: the mjtStage each step
    computes at the new state. Times in s: ``step_limit`` (control steps of an episode),
    ``late_time_s`` (the last step's start), ``time_limit_s``. ``release_distance_m``,
    ``reward_margin_m`` (m), ``gaussian_scale`` (dm_control's tolerance at value 0.1),
    ``dqvel_max`` (rad/s: the contact-free bound's largest velocity change in a step) and
    ``gaussian_reward`` (the task's reward is the Gaussian tolerance of swing_grasp, not
    swing_grasp_rl's shaped one).
    """

    hand_site: int
    target_body: int
    rear_body: int
    eq_grasp: int
    link2_geoms: np.ndarray
    link2_closed_contype: np.ndarray
    link2_closed_conaffinity: np.ndarray
    ctrl_max: np.ndarray
    base_flags: int
    free_flags: int
    obs_cols: np.ndarray
    qvel_col: int
    hand_velocity_cols: np.ndarray
    step_stage: int
    step_limit: float
    late_time_s: float
    time_limit_s: float
    release_distance_m: float
    reward_margin_m: float
    gaussian_scale: float
    dqvel_max: float
    gaussian_reward: bool


__all__ = ["BatchBuffers", "BatchLayout", "state_offset"]
