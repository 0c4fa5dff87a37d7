"""Potential-based reward shaping (Ng, Harada and Russell 1999) of swing_grasp_rl's grasp reward."""

from __future__ import annotations

import numpy as np
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

from brachiation_mj.mjcf.hands import MAX_GRASP_SPEED
from brachiation_mj.rl.envs import OBSERVATION_SIZE, hand_distance, hand_speed
from brachiation_mj.robot.params import bar_spacing
from brachiation_mj.suite.swing_rl import shaped_reward


def potential(obs: np.ndarray, scale: float, max_grasp_speed_mps: float = MAX_GRASP_SPEED) -> np.ndarray:
    """Phi(s) = scale * (0.5 far + 0.5 near * slow) of hook2_tip's distance to bar_target and
    its speed, read from the flat observations (B, 14): swing_grasp_rl's step reward
    (:func:`~brachiation_mj.suite.swing_rl.shaped_reward`, not grasped) used as a potential."""
    obs = np.asarray(obs, dtype=np.float64).reshape(-1, OBSERVATION_SIZE)
    return scale * shaped_reward(
        hand_distance(obs),
        hand_speed(obs),
        False,
        0.0,
        reward_margin_m=2.0 * bar_spacing(),
        max_grasp_speed_mps=max_grasp_speed_mps,
    )


def shaped_rewards(reward, grasped, terminated, phi, phi_next, gamma: float) -> np.ndarray:
    """Potential-based shaping on the sparse grasp reward:
    ``r' = r_grasp + gamma * Phi(s') - Phi(s)``, Phi of an absorbing (terminated) state 0.
    ``r_grasp`` is the task's reward on the grasp step (1 + the decisions left), else 0, so
    the per-step terms that paid an agent for hovering beside the bar are gone: over an
    episode the shaping sums to ``gamma^T Phi(s_T) - Phi(s_0)``, and an optimal policy of the
    shaped reward is an optimal policy of the sparse one."""
    sparse = np.where(grasped, reward, 0.0)
    return sparse + gamma * np.where(terminated, 0.0, phi_next) - phi


class PotentialShaping(VecEnvWrapper):
    """The rewards of an :class:`~brachiation_mj.rl.sb3_env.SB3VecEnv` replaced by
    :func:`shaped_rewards` (training only: the curve, the episode returns of
    ``SB3VecEnv.episodes`` and the evaluation are the task's). At a time limit s' is the
    episode's last observation (the env is reset in the same step), which SB3 bootstraps from."""

    def __init__(self, venv: VecEnv, gamma: float, scale: float):
        super().__init__(venv)
        self.gamma, self.scale = gamma, scale
        self._phi: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        """Reset the wrapped environment and remember the potential of its first observations."""
        obs = self.venv.reset()
        assert isinstance(obs, np.ndarray)  # an SB3VecEnv's observations are one array
        self._phi = potential(obs, self.scale)
        return obs

    def step_wait(self):
        """The wrapped step with the rewards replaced by :func:`shaped_rewards` (an ended episode's
        potential from its terminal observation, 0 after a termination)."""
        obs, rewards, dones, infos = self.venv.step_wait()
        assert isinstance(obs, np.ndarray)  # an SB3VecEnv's observations are one array
        last = obs.copy()
        terminated = np.zeros(len(dones), dtype=bool)
        grasped = np.zeros(len(dones), dtype=bool)
        for i in np.flatnonzero(dones).tolist():
            last[i] = infos[i]["terminal_observation"]
            terminated[i] = not infos[i]["TimeLimit.truncated"]
            grasped[i] = infos[i]["is_success"]
        shaped = shaped_rewards(rewards, grasped, terminated, self._phi, potential(last, self.scale), self.gamma)
        self._phi = potential(obs, self.scale)  # the next episode's first state where reset
        return obs, shaped.astype(np.float32), dones, infos
