"""The ladder task as a gymnasium Env whose action is a residual to the gait's feed-forward.

The agent drives the motors of ``suite.load("brachiation", "ladder", task_kwargs={"bars":
N})`` (2 ms per action, the hands follow the ladder's rules by themselves) as a residual to
the gait's planned feed-forward: the applied supply fractions are
``clip(ff + RESIDUAL_SCALE * a, -1, 1)``, ``ff`` the planned torque of the current swing
(``sim.swing_plans.plan_swing``, either hand, in the holding hand's view) through the current drive
with zero feedback gains (:class:`LadderFeedForward`); the policy learns the feedback. The
observation is the task's dict flattened (keys alphabetical, as gymnasium's
FlattenObservation) plus the time since the current swing let go (:func:`ladder_observation`).
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np

from brachiation_mj import suite
from brachiation_mj.control.tracking import TrackingController
from brachiation_mj.mjcf import free
from brachiation_mj.mjcf.conventions import to_paper
from brachiation_mj.rl.residual import RESIDUAL_SCALE
from brachiation_mj.sim.swing_plans import plan_swing
from brachiation_mj.sim.swing_tracker import SwingTracker
from brachiation_mj.suite.reward import gaussian, reward_margin


class LadderFeedForward:
    """The gait's feed-forward of the current swing as supply fractions (the PD gains 0)."""

    def __init__(self) -> None:
        self._trackers: dict[int, SwingTracker] = {}

    def tracker(self, hand: int) -> SwingTracker:
        """Hand ``hand``'s regular swing's tracker with zero feedback gains (made once)."""
        if hand not in self._trackers:
            tracker = SwingTracker(plan_swing(hand))
            tracker.controller = TrackingController(
                tracker.plan.trajectory, tracker.motor, kp=(0.0, 0.0), kd=(0.0, 0.0)
            )
            self._trackers[hand] = tracker
        return self._trackers[hand]

    def __call__(self, env) -> tuple[np.ndarray, float]:
        """(supply fractions, time since the current swing began in s) of the ladder ``env``."""
        rec = env.task.traversal.swing.record
        d = env.physics.data.ptr
        hinges = list(free.HINGE_DOFS)
        t = float(d.time - rec.start_time_s)
        v = self.tracker(rec.hand).voltage(t, to_paper(d.qpos[hinges]), to_paper(d.qvel[hinges]))
        return np.clip(np.asarray(v) / self.tracker(rec.hand).motor.rated_voltage, -1, 1), t


def ladder_potential(observation: dict[str, Any], scale: float = 10.0) -> float:
    """Phi(s) = scale * (bars reached + g(d)), g the task's Gaussian of the free hand's
    distance d to its next bar (1 on the axis, 0.1 at twice the spacing): progress along the
    ladder, for potential-based shaping (``reward="potential"``)."""
    d = float(np.hypot(*observation["hand_to_next_bar"]))
    return scale * (float(observation["bars_reached"][0]) + float(gaussian(d, reward_margin())))


def ladder_observation(observation: dict[str, Any], keys: list[str], swing_time_s: float) -> np.ndarray:
    """The policy's float32 observation: ``observation[k]`` for ``keys`` in order, flattened,
    then the time since the current swing let go (s)."""
    parts = [np.asarray(observation[k], dtype=np.float64).ravel() for k in keys]
    return np.concatenate(parts + [np.array([swing_time_s])]).astype(np.float32)


def residual_action(feed_forward: np.ndarray, action, residual: bool = True) -> np.ndarray:
    """The supply fractions applied: ``clip(feed_forward + RESIDUAL_SCALE * clip(a), -1, 1)``
    (``residual`` False: the feed-forward alone)."""
    a = np.clip(np.asarray(action, dtype=np.float64), -1, 1) * RESIDUAL_SCALE
    return np.clip(feed_forward + (a if residual else 0.0), -1, 1)


class ResidualLadder(gymnasium.Env):
    """The ladder task (``bars`` bars, seeded ``seed``) as a gymnasium Env whose action is a
    residual to the feed-forward (``residual`` False: the action is ignored);
    ``reward="potential"``: the task's catch reward (1 per new bar) plus
    ``gamma * Phi(s') - Phi(s)`` of :func:`ladder_potential` (Phi = 0 after a termination)
    instead of the task's per-step term. :attr:`feed_forward_action` is the feed-forward of
    the last observation."""

    def __init__(self, bars: int, seed: int, residual: bool = True, reward: str = "task", gamma: float = 0.995):
        self.env = suite.load("brachiation", "ladder", task_kwargs={"bars": bars, "random": seed})
        self.ff = LadderFeedForward()
        self.residual = residual
        self.reward, self.gamma = reward, gamma
        self._phi = 0.0
        spec = self.env.observation_spec()
        self.keys = sorted(spec)
        size = sum(int(np.prod(spec[k].shape)) for k in self.keys) + 1
        self.observation_space = gymnasium.spaces.Box(-np.inf, np.inf, (size,), np.float32)
        self.action_space = gymnasium.spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.feed_forward_action = np.zeros(2)
        self._ts: Any = None  # the last dm_env.TimeStep

    def _obs(self, ts) -> np.ndarray:
        self.feed_forward_action, t = self.ff(self.env)
        return ladder_observation(ts.observation, self.keys, t)

    def reset(self, *, seed=None, options=None):
        """Reset the ladder task (``seed``: reseed its random state first); returns the first
        observation and an empty info."""
        if seed is not None:
            self.env.task.random.seed(seed)  # dm_control's Task.random, reseeded in place
        self._ts = self.env.reset()
        self._phi = ladder_potential(self._ts.observation)
        return self._obs(self._ts), {}

    def step(self, action):
        """One control step with the supply fractions feed-forward + residual ``action``:
        (observation, reward, terminated, truncated, info with ``bars_reached`` and ``status``)."""
        applied = residual_action(self.feed_forward_action, action, self.residual)
        ts = self._ts = self.env.step(applied)
        obs = self._obs(ts)
        out = self.env.task.outcome
        info = {"bars_reached": int(out.bars_reached), "status": out.status}
        terminated = ts.last() and ts.discount == 0.0
        truncated = ts.last() and not terminated
        reward = float(ts.reward)
        if self.reward == "potential":
            phi = 0.0 if terminated else ladder_potential(ts.observation)
            reward = (1.0 if reward == 1.0 else 0.0) + self.gamma * phi - self._phi
            self._phi = phi
        return obs, reward, terminated, truncated, info


__all__ = ["LadderFeedForward", "ResidualLadder", "ladder_observation", "ladder_potential", "residual_action"]
