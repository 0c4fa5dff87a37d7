"""Residual actions: the planned swing's feed-forward plus a policy's correction.

With a :class:`FeedForward` the policy's action a in [-1, 1]^2 is applied as
``clip(feed_forward + RESIDUAL_SCALE * a, -1, 1)`` (:func:`applied_actions`): a residual policy
learns a correction to the planned swing, not the swing itself.
"""

from __future__ import annotations

import numpy as np

from brachiation_mj.rl.envs import TIME_REMAINING, VELOCITY, joint_angles

#: The residual's share of the supply: ``clip(feed_forward + RESIDUAL_SCALE * a, -1, 1)``.
RESIDUAL_SCALE: float = 0.5


class FeedForward:
    """The planned swing's feed-forward as supply fractions, from a batch of observations:
    ``TrackingController(trajectory, kp=0, kd=0).voltage(t, q, qd) / supply`` (the planned
    torque through the current drive at the measured joint speeds), t = time_limit - the
    observation's time remaining."""

    def __init__(self, trajectory, time_limit_s: float):
        from brachiation_mj.control.tracking import TrackingController

        self.trajectory = trajectory
        self.controller = TrackingController(trajectory, kp=(0.0, 0.0), kd=(0.0, 0.0))
        self.supply = float(trajectory.motor.rated_voltage)
        self.time_limit_s = time_limit_s

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float64)
        t = self.time_limit_s - obs[:, TIME_REMAINING]
        q = joint_angles(obs)
        qd = obs[:, VELOCITY]
        out = np.empty((obs.shape[0], 2))
        for i in range(obs.shape[0]):
            out[i] = self.controller.voltage(float(t[i]), q[i], qd[i]) / self.supply
        return np.clip(out, -1.0, 1.0)


def applied_actions(actions: np.ndarray, obs: np.ndarray, feed_forward: FeedForward | None) -> np.ndarray:
    """The supply fractions sent to the environment for the policy's ``actions``."""
    a = np.asarray(actions, dtype=np.float64).reshape(obs.shape[0], -1)
    if feed_forward is None:
        return a
    return np.clip(feed_forward(obs) + RESIDUAL_SCALE * np.clip(a, -1.0, 1.0), -1.0, 1.0)
