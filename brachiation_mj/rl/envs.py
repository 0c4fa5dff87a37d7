"""The environments a policy trains and is evaluated on, and the columns of their observation.

:func:`make_env` gives the batched environment
(:class:`~brachiation_mj.suite.batched.BrachiationVectorEnv`), or :class:`SuiteVectorEnv` for
the task options the batched environment does not have (``randomize``). Both give flat float32
observations in the order of :data:`OBSERVATION_LAYOUT` and ``info["status"]`` as an index
into :data:`STATUSES`. This module is the one place in :mod:`brachiation_mj.rl` that imports
the batched environment.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from brachiation_mj.suite.batched import (
    OBSERVATION_LAYOUT,
    OBSERVATION_SIZE,
    STATUSES,
    TASKS,
    BrachiationVectorEnv,
    make,
)

#: ``info["status"]`` of a grasp.
GRASPED: int = STATUSES.index("grasped")
#: ``info["status"]`` of an episode still running.
RUNNING: int = STATUSES.index("running")


def columns(key: str) -> slice:
    """The columns of observation ``key`` (a name of :data:`OBSERVATION_LAYOUT`) in a flat row."""
    start = 0
    for name, size in OBSERVATION_LAYOUT:
        if name == key:
            return slice(start, start + size)
        start += size
    raise KeyError(key)


ORIENTATIONS = columns("orientations")  # sin(theta1..3), cos(theta1..3)
VELOCITY = columns("velocity")  # theta1..3' (rad/s)
HAND_TO_TARGET = columns("hand_to_target")  # hook2_tip -> bar_target (x, z) (m)
HAND_VELOCITY = columns("hand_velocity")  # hook2_tip's velocity (x, z) (m/s)
TIME_REMAINING = columns("time_remaining").start  # the time limit minus the time (s)


def joint_angles(obs: np.ndarray) -> np.ndarray:
    """theta1..3 (rad) of flat observations (B, 14), from their sines and cosines."""
    return np.arctan2(obs[:, ORIENTATIONS][:, :3], obs[:, ORIENTATIONS][:, 3:])


def hand_distance(obs: np.ndarray) -> np.ndarray:
    """hook2_tip's distance (m) to bar_target's axis, of flat observations (B, 14)."""
    d = obs[:, HAND_TO_TARGET]
    return np.hypot(d[:, 0], d[:, 1])


def hand_speed(obs: np.ndarray) -> np.ndarray:
    """hook2_tip's speed (m/s), of flat observations (B, 14)."""
    v = obs[:, HAND_VELOCITY]
    return np.hypot(v[:, 0], v[:, 1])


def flat_observation(observation: dict[str, Any]) -> np.ndarray:
    """A dm_control observation dict as the batched environment's float32 row (14,)."""
    return np.concatenate([np.asarray(observation[k], dtype=np.float64).ravel() for k, _ in OBSERVATION_LAYOUT]).astype(
        np.float32
    )


class SuiteVectorEnv:
    """B dm_control environments ``suite.load("brachiation", task, task_kwargs={"random":
    seed + i, **task_kwargs})`` with the interface of
    :class:`~brachiation_mj.suite.batched.BrachiationVectorEnv` that
    :class:`~brachiation_mj.rl.sb3_env.SB3VecEnv` and the evaluation use (flat float32
    observations in the order of ``OBSERVATION_LAYOUT``, ``info["status"]``,
    ``reset(options={"reset_mask": ...})``), stepped one after another in Python: for the task
    options the batched environment does not have (``randomize``). Terminated = discount 0,
    truncated = the time limit, as the batched environment."""

    render_mode = None

    def __init__(self, task: str, num_envs: int, seed: int, **task_kwargs: Any):
        import gymnasium

        from brachiation_mj import suite

        self.num_envs = num_envs
        self.envs = [
            suite.load("brachiation", task, task_kwargs={"random": seed + i, **task_kwargs}) for i in range(num_envs)
        ]
        first = self.envs[0].task
        self.time_limit_s = first.time_limit
        self.single_observation_space = gymnasium.spaces.Box(
            -np.inf, np.inf, shape=(OBSERVATION_SIZE,), dtype=np.float32
        )
        self.single_action_space = gymnasium.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self._obs = np.zeros((num_envs, OBSERVATION_SIZE), dtype=np.float32)
        self._status = np.zeros(num_envs, dtype=np.int8)

    # the grasp test, read and set as the batched environment's attributes (ToleranceCurriculum
    # sets them): each set reaches every task (SwingGrasp.set_grasp_test)
    @property
    def capture_radius_m(self) -> float:
        """The tasks' grasp capture radius (m)."""
        return self.envs[0].task.capture_radius

    @capture_radius_m.setter
    def capture_radius_m(self, value: float) -> None:
        for env in self.envs:
            env.task.set_grasp_test(value, env.task.max_grasp_speed)

    @property
    def max_grasp_speed_mps(self) -> float:
        """The tasks' largest hand speed at which a grasp holds (m/s)."""
        return self.envs[0].task.max_grasp_speed

    @max_grasp_speed_mps.setter
    def max_grasp_speed_mps(self, value: float) -> None:
        for env in self.envs:
            env.task.set_grasp_test(env.task.capture_radius, value)

    def reset(self, *, seed=None, options=None):
        """Reset every environment, or those of ``options["reset_mask"]`` (booleans per
        environment); ``seed`` (an int: environment i gets seed + i, or one per environment)
        reseeds their tasks first. Returns the flat observations and ``{"status": ...}`` (indices
        into :data:`~brachiation_mj.suite.batched.STATUSES`)."""
        mask = (options or {}).get("reset_mask")
        ids = range(self.num_envs) if mask is None else np.flatnonzero(mask).tolist()
        for i in ids:
            env = self.envs[i]
            if seed is not None:
                env.task.reseed(seed[i] if isinstance(seed, (list, tuple, np.ndarray)) else seed + i)
            self._obs[i] = flat_observation(env.reset().observation)
            self._status[i] = RUNNING
        return self._obs.copy(), {"status": self._status.copy()}

    def step(self, actions):
        """Step every environment with its row of ``actions`` (supply fractions); returns gymnasium's
        (observations, rewards, terminated, truncated, info) with each outcome's status in
        ``info["status"]``, as :class:`~brachiation_mj.suite.batched.BrachiationVectorEnv` does."""
        B = self.num_envs
        rewards = np.zeros(B)
        terminated = np.zeros(B, dtype=bool)
        truncated = np.zeros(B, dtype=bool)
        for i, env in enumerate(self.envs):
            ts = env.step(np.asarray(actions[i], dtype=np.float64))
            self._obs[i] = flat_observation(ts.observation)
            rewards[i] = ts.reward
            self._status[i] = STATUSES.index(env.task.outcome.status)
            if ts.last():
                terminated[i] = ts.discount == 0.0
                truncated[i] = not terminated[i]
        return self._obs.copy(), rewards, terminated, truncated, {"status": self._status.copy()}

    def close(self) -> None:
        """Drop the environments."""
        self.envs = []


#: What :func:`make_env` returns.
VectorEnv = BrachiationVectorEnv | SuiteVectorEnv


def make_env(task: str, num_envs: int, seed: int, nthread: int | None = None, **task_kwargs: Any) -> VectorEnv:
    """The batched environment, or :class:`SuiteVectorEnv` for ``randomize``; env i starts
    from ``RandomState(seed + i)``."""
    if task_kwargs.get("randomize") is not None:
        return SuiteVectorEnv(task, num_envs, seed, **task_kwargs)
    return make(task, num_envs=num_envs, seed=seed, nthread=nthread, **task_kwargs)


__all__ = [
    "GRASPED",
    "HAND_TO_TARGET",
    "HAND_VELOCITY",
    "OBSERVATION_LAYOUT",
    "OBSERVATION_SIZE",
    "ORIENTATIONS",
    "RUNNING",
    "STATUSES",
    "TASKS",
    "TIME_REMAINING",
    "VELOCITY",
    "BrachiationVectorEnv",
    "SuiteVectorEnv",
    "VectorEnv",
    "columns",
    "flat_observation",
    "hand_distance",
    "hand_speed",
    "joint_angles",
    "make_env",
]
