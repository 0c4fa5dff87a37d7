"""The batched brachiation environment with Stable-Baselines3's VecEnv API.

SB3 2.9 has its own VecEnv API, not gymnasium's VectorEnv: :class:`SB3VecEnv` adapts one.
"""

from __future__ import annotations

import time

import numpy as np
from stable_baselines3.common.vec_env import VecEnv

from brachiation_mj.rl.envs import GRASPED, STATUSES, VectorEnv
from brachiation_mj.rl.residual import FeedForward, applied_actions

#: Training env i of a run with seed s starts from ``RandomState(SEED_STRIDE * s + i)``.
SEED_STRIDE: int = 1000


class SB3VecEnv(VecEnv):
    """A :class:`brachiation_mj.suite.batched.BrachiationVectorEnv` (or
    :class:`~brachiation_mj.rl.envs.SuiteVectorEnv`) with SB3's VecEnv API.

    SB3 resets an environment in the step that ends its episode: the returned observation is
    the next episode's first, the last one is ``infos[i]["terminal_observation"]``,
    ``infos[i]["TimeLimit.truncated"]`` marks the time limit. The adapter resets ended
    environments at once (``reset_mask``), so the vector env's next-step autoreset never runs.
    Each finished episode adds ``infos[i]["episode"]`` (``r`` return, ``l`` steps, ``t`` wall
    s), ``infos[i]["is_success"]`` (a grasp) and ``infos[i]["status"]`` (the outcome), and is
    appended to :attr:`episodes` as (return, length, status name). With ``feed_forward``
    the actions are residuals to it (:func:`~brachiation_mj.rl.residual.applied_actions`).
    """

    def __init__(self, env: VectorEnv, feed_forward: FeedForward | None = None):
        self.env = env
        self.feed_forward = feed_forward
        self._obs: np.ndarray | None = None
        super().__init__(env.num_envs, env.single_observation_space, env.single_action_space)
        self._actions: np.ndarray | None = None
        self._return = np.zeros(self.num_envs)
        self._length = np.zeros(self.num_envs, dtype=np.int64)
        self._start = time.perf_counter()
        self.episodes: list[tuple[float, int, str]] = []

    def seed(self, seed: int | None = None):
        """SB3's seeding (``PPO(seed=s)`` calls it): env i's next reset reseeds it with
        ``SEED_STRIDE * s + i`` (SB3's own would be ``s + i``)."""
        if seed is None:
            return super().seed(seed)
        self._seeds = [SEED_STRIDE * int(seed) + i for i in range(self.num_envs)]
        return self._seeds

    def reset(self) -> np.ndarray:
        """Reset every environment (with the seeds :meth:`seed` set, then forgotten) and the
        episode returns; returns the observations."""
        seed = None
        seeds = [s for s in self._seeds if s is not None]  # seed() sets all, _reset_seeds() clears all
        if seeds:
            seed = [int(s) for s in seeds]
        obs, _ = self.env.reset(seed=seed)
        self._obs = obs
        self._reset_seeds()
        self._return[:] = 0.0
        self._length[:] = 0
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        """Keep ``actions`` for :meth:`step_wait` (as residuals to the feed-forward when there is one)."""
        assert self._obs is not None  # SB3 resets before it steps
        self._actions = applied_actions(actions, self._obs, self.feed_forward)

    def step_wait(self):
        """Step with the actions kept; returns SB3's (observations, rewards, dones, infos), an ended
        environment reset at once with its episode's figures in its info (class docstring)."""
        obs, rewards, terminated, truncated, info = self.env.step(self._actions)
        dones = terminated | truncated
        self._return += rewards
        self._length += 1
        infos: list[dict] = [{} for _ in range(self.num_envs)]
        if dones.any():
            ended = np.flatnonzero(dones)
            status = info["status"]
            for i in ended.tolist():
                name = STATUSES[int(status[i])]
                infos[i] = {
                    "terminal_observation": obs[i].copy(),
                    "TimeLimit.truncated": bool(truncated[i] and not terminated[i]),
                    "episode": {
                        "r": float(self._return[i]),
                        "l": int(self._length[i]),
                        "t": round(time.perf_counter() - self._start, 6),
                    },
                    "is_success": bool(status[i] == GRASPED),
                    "status": name,
                }
                self.episodes.append((float(self._return[i]), int(self._length[i]), name))
            first, _ = self.env.reset(options={"reset_mask": dones})
            obs[ended] = first[ended]
            self._return[ended] = 0.0
            self._length[ended] = 0
        self._obs = obs
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        """Close the batched environment."""
        self.env.close()

    def get_attr(self, attr_name, indices=None):
        """The batched environment's attribute ``attr_name``, once per index of ``indices``."""
        return [getattr(self.env, attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name, value, indices=None) -> None:
        """Refused (AttributeError): the batched environment has no per-environment attributes."""
        raise AttributeError("the batched environment has no per-env attributes to set")

    def env_method(self, method_name, *method_args, indices=None, **method_kwargs):
        """Refused (AttributeError): the batched environment has no per-environment methods."""
        raise AttributeError("the batched environment has no per-env methods")

    def env_is_wrapped(self, wrapper_class, indices=None):
        """False for every index of ``indices``: no environment is wrapped."""
        return [False for _ in self._get_indices(indices)]
