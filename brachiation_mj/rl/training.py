"""PPO (Stable-Baselines3) on a batched swing task: train, save the run, evaluate it.

:func:`train` trains on ``make_env(task, num_envs, 1000 * seed)`` through
:class:`~brachiation_mj.rl.sb3_env.SB3VecEnv`, logs a learning curve, saves the policy and
evaluates it (:func:`~brachiation_mj.rl.evaluation.evaluate`, the task's own grasp test).
It writes the run directory of :mod:`brachiation_mj.rl.runs`. Steps are control steps (2 ms
in swing_grasp, 10 ms in swing_grasp_rl).
"""

from __future__ import annotations

import dataclasses
import os
import time
from pathlib import Path
from typing import Any

from brachiation_mj.checks import Progress, report
from brachiation_mj.rl import runs
from brachiation_mj.rl.config import TrainConfig
from brachiation_mj.rl.evaluation import evaluate
from brachiation_mj.rl.residual import RESIDUAL_SCALE


def load_average() -> str:
    """The 1-, 5- and 15-minute load averages as text (``unknown`` where the OS has none)."""
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:  # pragma: no cover
        return "unknown"


def planned_swing(path: Path | None, progress: Progress | None = None):
    """The planned swing saved at ``path`` (.npz), or (None) the least-effort swing solved."""
    from brachiation_mj.planning.trajectory import Trajectory

    if path is not None:
        return Trajectory.load(path)
    from brachiation_mj.planning import collocation

    report(progress, 0, None, "planning the swing (collocation.solve(T='auto'))")
    return collocation.solve(T="auto").trajectory


def train(config: TrainConfig, progress: Progress | None = None) -> dict:
    """Train PPO as ``config`` says, write the run directory ``config.out`` and return the
    evaluation (evaluation.json's content). ``progress`` gets a curve row's steps and grasp
    rate at each logging interval."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.logger import Logger
    from stable_baselines3.common.vec_env import VecEnv, VecNormalize

    from brachiation_mj.atomic import check_output
    from brachiation_mj.rl.callbacks import CurveLogger
    from brachiation_mj.rl.curriculum import ToleranceCurriculum
    from brachiation_mj.rl.envs import make_env
    from brachiation_mj.rl.residual import FeedForward
    from brachiation_mj.rl.sb3_env import SEED_STRIDE, SB3VecEnv
    from brachiation_mj.rl.shaping import PotentialShaping

    hp = config.hyperparameters
    out = check_output(config.out, kind="files_in", name="out")
    out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(config.threads)
    load_before = load_average()
    task_kwargs: dict[str, Any] = config.task_kwargs
    base = make_env(config.task, hp.num_envs, SEED_STRIDE * config.seed, nthread=config.nthread, **task_kwargs)
    feed_forward = None
    residual = None
    if config.residual:
        trajectory = planned_swing(config.trajectory, progress)
        feed_forward = FeedForward(trajectory, base.time_limit_s)
        trajectory.save(out / runs.TRAJECTORY_FILE)
        residual = {
            "scale": RESIDUAL_SCALE,
            "trajectory": runs.TRAJECTORY_FILE,
            "rule": "clip(feed_forward + scale * action, -1, 1), feed-forward of the planned swing",
        }
    venv = SB3VecEnv(base, feed_forward)
    train_env: VecEnv = venv
    if hp.reward == "potential":
        train_env = PotentialShaping(venv, hp.gamma, hp.potential_scale)
    if hp.normalize:
        train_env = VecNormalize(train_env, norm_obs=True, norm_reward=True, gamma=hp.gamma)
    model = PPO(
        "MlpPolicy",
        train_env,
        n_steps=hp.n_steps,
        batch_size=hp.batch_size,
        n_epochs=hp.n_epochs,
        learning_rate=hp.learning_rate,
        gamma=hp.gamma,
        gae_lambda=hp.gae_lambda,
        clip_range=hp.clip_range,
        ent_coef=hp.ent_coef,
        vf_coef=hp.vf_coef,
        max_grad_norm=hp.max_grad_norm,
        seed=config.seed,
        device="cpu",
        use_sde=hp.use_sde,
        sde_sample_freq=hp.sde_sample_freq,
        policy_kwargs={"log_std_init": hp.log_std_init, "net_arch": {"pi": list(hp.net_arch), "vf": list(hp.net_arch)}},
    )
    # SB3's own logger would make an empty SB3-<date> directory in the system's temp directory
    # at every run; the run keeps its own record (the curve and the evaluation in ``out``)
    model.set_logger(Logger(folder=None, output_formats=[]))
    t0 = time.perf_counter()
    title = (
        f"PPO{' (residual to the planned feed-forward)' if config.residual else ''} on "
        f"{config.task}, seed {config.seed}, {hp.num_envs} envs (load {load_before})"
    )
    logger = CurveLogger(venv, out, config.log_every, t0 + 60.0 * config.minutes, title, progress, config.steps)
    callbacks: list[BaseCallback] = [logger]
    curriculum = None
    if hp.curriculum == "tolerance":
        curriculum = ToleranceCurriculum(venv)
        callbacks.insert(0, curriculum)
    model.learn(total_timesteps=config.steps, callback=callbacks)
    logger.log_row()
    wall = time.perf_counter() - t0
    load_after = load_average()
    normalizer = train_env if hp.normalize else None
    files = runs.save_policy(out, model, normalizer)
    report(
        progress,
        int(model.num_timesteps),
        config.steps,
        f"trained in {wall:.0f} s; evaluating {config.eval_episodes} episodes",
    )
    result = evaluate(model, config.task, config.eval_episodes, normalizer, feed_forward, **task_kwargs)
    record = {
        "kind": "swing",
        "task": config.task,
        "task_kwargs": task_kwargs,
        **files,
        "residual": residual,
        "seed": config.seed,
        "algorithm": "PPO (stable-baselines3)",
        "hyperparameters": dataclasses.asdict(hp),
        "steps_trained": int(model.num_timesteps),
        "wall_s": round(wall, 1),
        "budget_minutes": config.minutes,
        "budget_steps": config.steps,
        "training_seeds": f"RandomState({SEED_STRIDE} * {config.seed} + i), i = 0..{hp.num_envs - 1}",
        "evaluation_seeds": result["seeds"],
        "load_average_before": load_before,
        "load_average_after": load_after,
        "cpus": os.cpu_count(),
        "torch_threads": config.threads,
        "env_threads": config.nthread,
    }
    if curriculum is not None:
        record["curriculum_levels"] = curriculum.levels_record()
    runs.write_json(out / runs.CONFIG_FILE, record)
    runs.write_json(out / runs.EVALUATION_FILE, result)
    return result
