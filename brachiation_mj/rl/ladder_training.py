"""Residual PPO on the ladder's first swings: train, save the run, evaluate it.

:func:`train_ladder` trains on :class:`~brachiation_mj.rl.ladder_env.ResidualLadder` envs
(training env i draws its episodes from ``RandomState(seed + i)``, SB3's seeding of a
DummyVecEnv) and writes the run directory of :mod:`brachiation_mj.rl.runs`: ``curve.csv``
(bars reached per training episode, per interval), ``evaluation.json`` (per episode bars
reached and the outcome, the residual policy and the feed-forward alone), ``config.json``,
``policy.zip``, ``vecnormalize.pkl``. :func:`evaluate_ladder` runs evaluation episode k from
``RandomState(seed + k)``, seed 10**6 by default.
"""

from __future__ import annotations

import csv
import functools
import time
from collections import Counter
from collections.abc import Callable

import gymnasium
import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from brachiation_mj.atomic import atomic_path
from brachiation_mj.checks import Progress, report
from brachiation_mj.rl import runs
from brachiation_mj.rl.config import LadderConfig
from brachiation_mj.rl.evaluation import EVAL_SEED_BASE, seeds_text
from brachiation_mj.rl.ladder_env import ResidualLadder
from brachiation_mj.rl.residual import RESIDUAL_SCALE
from brachiation_mj.rl.training import load_average

#: The columns of a ladder run's curve.csv: the interval's last step, the wall time (s), the
#: training episodes finished in it, their mean bars reached, and the share reaching the end.
LADDER_CURVE_FIELDS: tuple[str, ...] = ("steps", "wall_s", "episodes", "mean_bars_reached", "all_reached")
#: Training episodes per curve row.
EPISODES_PER_ROW: int = 32


def evaluate_ladder(
    model, normalizer, bars: int, episodes: int, residual: bool = True, *, seed: int = EVAL_SEED_BASE
) -> dict:
    """``episodes`` episodes of :class:`ResidualLadder` (``bars`` bars), episode k from
    RandomState(seed + k), run by ``model`` (deterministic; None: zero residuals) through
    ``normalizer`` (or None); ``residual`` False: the feed-forward alone."""
    rows = []
    for k in range(episodes):
        env = ResidualLadder(bars, seed + k, residual)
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
        rows.append(
            {
                "seed": seed + k,
                "bars_reached": int(out.bars_reached),
                "status": out.status,
                "impact_speeds_mps": [s.impact_speed_mps for s in out.swings if s.status == "grasped"],
            }
        )
    reached = [r["bars_reached"] for r in rows]
    return {
        "task": "ladder",
        "bars": bars,
        "swings_to_do": bars - 2,
        "episodes": episodes,
        "seed": seed,
        "seeds": seeds_text(seed, episodes),
        "mean_bars_reached": float(np.mean(reached)),
        "bars_reached_histogram": {str(n): reached.count(n) for n in range(bars - 1)},
        "outcomes": dict(Counter(r["status"] for r in rows)),
        "episodes_detail": rows,
    }


class BarsLogger(BaseCallback):
    """Every :data:`EPISODES_PER_ROW` finished training episodes (or at the deadline,
    ``time.perf_counter()`` s, where the training stops): a curve row of the bars reached,
    reported to ``progress`` as ``(steps, None, "mean bars reached 1.25")``."""

    def __init__(self, bars: int, deadline: float, progress: Progress | None = None):
        super().__init__()
        self.bars, self.deadline, self.progress = bars, deadline, progress
        self.rows: list[dict] = []
        self._buf: list[int] = []
        self._t0 = time.perf_counter()

    def _on_step(self) -> bool:
        for info in self.locals["infos"]:
            if "episode" in info:
                self._buf.append(int(info["bars_reached"]))
        now = time.perf_counter()
        if (len(self._buf) >= EPISODES_PER_ROW or now >= self.deadline) and self._buf:
            self.rows.append(
                {
                    "steps": self.num_timesteps,
                    "wall_s": round(now - self._t0, 1),
                    "episodes": len(self._buf),
                    "mean_bars_reached": float(np.mean(self._buf)),
                    "all_reached": float(np.mean(np.array(self._buf) == self.bars - 2)),
                }
            )
            report(
                self.progress, self.num_timesteps, None, f"mean bars reached {self.rows[-1]['mean_bars_reached']:.2f}"
            )
            self._buf = []
        return time.perf_counter() < self.deadline


def train_ladder(config: LadderConfig, progress: Progress | None = None) -> dict:
    """Train residual PPO on the ladder as ``config`` says, write the run directory
    ``config.out``, return the evaluation (the residual policy and the feed-forward alone)."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import Logger
    from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor, VecNormalize

    from brachiation_mj.atomic import check_output

    out = check_output(config.out, kind="files_in", name="out")
    out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(1)
    load_before = load_average()
    envs: list[Callable[[], gymnasium.Env]] = [
        functools.partial(ResidualLadder, config.bars, config.seed + i, reward=config.reward, gamma=config.gamma)
        for i in range(config.num_envs)
    ]
    venv = VecMonitor(DummyVecEnv(envs), info_keywords=("bars_reached",))
    train_env = VecNormalize(venv, gamma=config.gamma)
    model = PPO(
        "MlpPolicy",
        train_env,
        n_steps=config.n_steps,
        batch_size=1024,
        n_epochs=10,
        learning_rate=3e-4,
        gamma=config.gamma,
        gae_lambda=0.95,
        seed=config.seed,
        device="cpu",
        policy_kwargs={"log_std_init": config.log_std_init, "net_arch": {"pi": [128, 128], "vf": [128, 128]}},
    )
    model.set_logger(Logger(folder=None, output_formats=[]))  # SB3's own would leave /tmp/SB3-<date>
    t0 = time.perf_counter()
    logger = BarsLogger(config.bars, t0 + 60 * config.minutes, progress)
    model.learn(total_timesteps=10**9, callback=logger)
    wall = time.perf_counter() - t0
    with atomic_path(out / "curve.csv") as tmp, open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=LADDER_CURVE_FIELDS)
        w.writeheader()
        w.writerows(logger.rows)
    files = runs.save_policy(out, model, train_env)
    report(
        progress, int(model.num_timesteps), None, f"trained in {wall:.0f} s; evaluating {config.eval_episodes} episodes"
    )
    result = {
        "residual_policy": evaluate_ladder(model, train_env, config.bars, config.eval_episodes),
        "feed_forward_alone": evaluate_ladder(None, None, config.bars, config.eval_episodes, False),
    }
    record = {
        "kind": "ladder",
        "task": "ladder",
        "task_kwargs": {"bars": config.bars},
        **files,
        "residual": {
            "scale": RESIDUAL_SCALE,
            "feed_forward": "gait",
            "rule": "clip(feed_forward + scale * action, -1, 1), feed-forward of the gait's planned swing",
        },
        "bars": config.bars,
        "seed": config.seed,
        "reward": config.reward,
        "num_envs": config.num_envs,
        "n_steps": config.n_steps,
        "gamma": config.gamma,
        "log_std_init": config.log_std_init,
        "steps_trained": int(model.num_timesteps),
        "wall_s": round(wall, 1),
        "load_average_before": load_before,
        "load_average_after": load_average(),
    }
    runs.write_json(out / runs.CONFIG_FILE, record)
    runs.write_json(out / runs.EVALUATION_FILE, result)
    return result
