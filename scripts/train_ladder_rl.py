"""Residual PPO on the ladder's first swings (extra ``rl``).

    python scripts/train_ladder_rl.py --bars 4 --minutes 10 --seed 0 --out runs/ladder

The agent drives the motors of ``suite.load("brachiation", "ladder", task_kwargs={"bars":
N})`` (2 ms per action, the hands follow the ladder's rules by themselves) as a residual to
the gait's planned feed-forward: the applied supply fractions are
``clip(ff + RESIDUAL_SCALE * a, -1, 1)``, ``ff`` the planned torque of the current swing
(``sim.gait.plan_swing``, either hand, in the holding hand's view) through the current drive
with zero feedback gains (:class:`LadderFeedForward`); the policy learns the feedback. The
observation is the task's dict flattened (gymnasium's FlattenObservation, keys alphabetical)
plus the time since the current swing let go. Seeds: training env i draws its episodes from
``RandomState(seed + i)`` (SB3's seeding of a DummyVecEnv), evaluation episode k from
``RandomState(10**6 + k)``.
Writes into ``--out`` (atomically): ``curve.csv`` (bars reached per training episode, per
interval), ``evaluation.json`` (per episode bars reached and the outcome, the residual policy
and the feed-forward alone), ``config.json``, ``policy.zip``, ``vecnormalize.pkl``.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
import time
from pathlib import Path

import gymnasium
import numpy as np

from brachiation_mj import suite
from brachiation_mj.atomic import atomic_path
from brachiation_mj.control.tracking import TrackingController
from brachiation_mj.mjcf import free
from brachiation_mj.mjcf.conventions import to_paper
from brachiation_mj.robot.params import bar_spacing
from brachiation_mj.sim import gait
from brachiation_mj.suite.swing import GAUSSIAN_SCALE

EVAL_SEED_BASE = 10**6
RESIDUAL_SCALE = 0.5


class LadderFeedForward:
    """The gait's feed-forward of the current swing as supply fractions (the PD gains 0)."""

    def __init__(self):
        self._trackers: dict[int, gait.SwingTracker] = {}

    def tracker(self, hand: int) -> gait.SwingTracker:
        if hand not in self._trackers:
            tracker = gait.SwingTracker(gait.plan_swing(hand))
            tracker.controller = TrackingController(tracker.plan.trajectory, tracker.motor,
                                                    kp=(0.0, 0.0), kd=(0.0, 0.0))
            self._trackers[hand] = tracker
        return self._trackers[hand]

    def __call__(self, env) -> tuple[np.ndarray, float]:
        """(supply fractions, time since the current swing began in s)."""
        rec = env.task.traversal.swing.record
        d = env.physics.data.ptr
        hinges = list(free.HINGE_DOFS)
        t = float(d.time - rec.start_time_s)
        v = self.tracker(rec.hand).voltage(t, to_paper(d.qpos[hinges]), to_paper(d.qvel[hinges]))
        return np.clip(np.asarray(v) / self.tracker(rec.hand).motor.rated_voltage, -1, 1), t


def ladder_potential(observation, scale: float = 10.0) -> float:
    """Phi(s) = scale * (bars reached + g(d)), g the task's Gaussian of the free hand's
    distance d to its next bar (1 on the axis, 0.1 at twice the spacing): progress along the
    ladder, for potential-based shaping (``--reward potential``)."""
    d = float(np.hypot(*observation["hand_to_next_bar"]))
    x = d / (2.0 * bar_spacing()) * GAUSSIAN_SCALE
    return scale * (float(observation["bars_reached"][0]) + math.exp(-0.5 * x * x))


class ResidualLadder(gymnasium.Env):
    """The ladder task as a gymnasium Env whose action is a residual to the feed-forward;
    ``reward="potential"``: the task's catch reward (1 per new bar) plus
    ``gamma * Phi(s') - Phi(s)`` of :func:`ladder_potential` (Phi = 0 after a termination)
    instead of the task's per-step term."""

    def __init__(self, bars: int, seed: int, residual: bool = True, reward: str = "task",
                 gamma: float = 0.995):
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
        self._ts = None

    def _obs(self, ts) -> np.ndarray:
        self._ff, t = self.ff(self.env)
        parts = [np.asarray(ts.observation[k], dtype=np.float64).ravel() for k in self.keys]
        return np.concatenate(parts + [np.array([t])]).astype(np.float32)

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self.env.task._random = np.random.RandomState(seed)  # dm_control's Task.random
        self._ts = self.env.reset()
        self._phi = ladder_potential(self._ts.observation)
        return self._obs(self._ts), {}

    def step(self, action):
        a = np.clip(np.asarray(action, dtype=np.float64), -1, 1) * RESIDUAL_SCALE
        applied = np.clip(self._ff + (a if self.residual else 0.0), -1, 1)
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


def evaluate(model, normalizer, bars: int, episodes: int, residual: bool = True) -> dict:
    rows = []
    for k in range(episodes):
        env = ResidualLadder(bars, EVAL_SEED_BASE + k, residual)
        obs, _ = env.reset()
        done = False
        while not done:
            if model is None:
                action = np.zeros(2)
            else:
                x = normalizer.normalize_obs(obs[None]) if normalizer is not None else obs[None]
                action = model.predict(x, deterministic=True)[0][0]
            obs, _, term, trunc, info = env.step(action)
            done = term or trunc
        out = env.env.task.outcome
        rows.append({"seed": EVAL_SEED_BASE + k, "bars_reached": int(out.bars_reached),
                     "status": out.status,
                     "impact_speeds_mps": [s.impact_speed_mps for s in out.swings
                                           if s.status == "grasped"]})
    reached = [r["bars_reached"] for r in rows]
    failures: dict[str, int] = {}
    for r in rows:
        failures[r["status"]] = failures.get(r["status"], 0) + 1
    return {"bars": bars, "swings_to_do": bars - 2, "episodes": episodes,
            "seeds": f"RandomState({EVAL_SEED_BASE} + k), k = 0..{episodes - 1}",
            "mean_bars_reached": float(np.mean(reached)),
            "bars_reached_histogram": {str(n): reached.count(n) for n in range(bars - 1)},
            "outcomes": failures, "episodes_detail": rows}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--bars", type=int, default=4)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument("--num-envs", type=int, default=16)
    parser.add_argument("--n-steps", type=int, default=256)
    parser.add_argument("--gamma", type=float, default=0.995)
    parser.add_argument("--log-std-init", type=float, default=-1.0)
    parser.add_argument("--eval-episodes", type=int, default=50)
    parser.add_argument("--reward", choices=("task", "potential"), default="task")
    parser.add_argument("--out", type=Path, default=Path("runs/ladder"))
    args = parser.parse_args(argv)
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import Logger
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor, VecNormalize

    torch.set_num_threads(1)
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    load_before = " ".join(f"{x:.2f}" for x in os.getloadavg())
    venv = VecMonitor(DummyVecEnv([lambda i=i: ResidualLadder(args.bars, args.seed + i, reward=args.reward,
                                                  gamma=args.gamma)
                                   for i in range(args.num_envs)]), info_keywords=("bars_reached",))
    train_env = VecNormalize(venv, gamma=args.gamma)
    model = PPO("MlpPolicy", train_env, n_steps=args.n_steps, batch_size=1024, n_epochs=10,
                learning_rate=3e-4, gamma=args.gamma, gae_lambda=0.95, seed=args.seed,
                device="cpu", policy_kwargs={"log_std_init": args.log_std_init,
                                             "net_arch": {"pi": [128, 128], "vf": [128, 128]}})
    model.set_logger(Logger(folder=None, output_formats=[]))  # SB3's own would leave /tmp/SB3-<date>
    rows: list[dict] = []
    t0 = time.perf_counter()
    deadline = t0 + 60 * args.minutes

    class Log(BaseCallback):
        def __init__(self):
            super().__init__()
            self.buf: list[int] = []

        def _on_step(self) -> bool:
            for info in self.locals["infos"]:
                if "episode" in info:
                    self.buf.append(int(info["bars_reached"]))
            if len(self.buf) >= 32 or time.perf_counter() >= deadline:
                if self.buf:
                    rows.append({"steps": self.num_timesteps,
                                 "wall_s": round(time.perf_counter() - t0, 1),
                                 "episodes": len(self.buf),
                                 "mean_bars_reached": float(np.mean(self.buf)),
                                 "all_reached": float(np.mean(np.array(self.buf) == args.bars - 2))})
                    print(f"[ladder] {rows[-1]}", file=sys.stderr)
                    self.buf = []
            return time.perf_counter() < deadline

    model.learn(total_timesteps=10**9, callback=Log())
    wall = time.perf_counter() - t0
    with atomic_path(out / "curve.csv") as tmp, open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=("steps", "wall_s", "episodes", "mean_bars_reached",
                                          "all_reached"))
        w.writeheader()
        w.writerows(rows)
    with atomic_path(out / "policy.zip") as tmp:
        model.save(tmp)
    train_env.training = False
    with atomic_path(out / "vecnormalize.pkl") as tmp:
        train_env.save(str(tmp))
    result = {"residual_policy": evaluate(model, train_env, args.bars, args.eval_episodes),
              "feed_forward_alone": evaluate(None, None, args.bars, args.eval_episodes, False)}
    config = {"bars": args.bars, "seed": args.seed, "reward": args.reward, "num_envs": args.num_envs,
              "n_steps": args.n_steps, "gamma": args.gamma, "log_std_init": args.log_std_init,
              "steps_trained": int(model.num_timesteps), "wall_s": round(wall, 1),
              "load_average_before": load_before,
              "load_average_after": " ".join(f"{x:.2f}" for x in os.getloadavg())}
    with atomic_path(out / "config.json") as tmp:
        tmp.write_text(json.dumps(config, indent=2))
    with atomic_path(out / "evaluation.json") as tmp:
        tmp.write_text(json.dumps(result, indent=2))
    print(json.dumps({k: {kk: vv for kk, vv in v.items() if kk != "episodes_detail"}
                      for k, v in result.items()}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
