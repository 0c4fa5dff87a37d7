"""Run directories: what a training run writes, and loading its policy again.

A run directory holds (each file written atomically):

- ``config.json``: what rebuilds the policy's environment -- ``kind`` (:data:`KINDS`), ``task``
  and ``task_kwargs``, ``policy`` (the SB3 PPO file's name), ``normalizer`` (the VecNormalize
  statistics' file name, or null), ``residual`` (null, or ``{"scale": ..., "trajectory":
  FILE}`` for a swing run, the planned swing saved beside it, or ``{"scale": ...,
  "feed_forward": "gait"}`` for a ladder run) -- and the run's record (hyperparameters,
  seeds, steps, wall time, load);
- ``policy.zip`` (SB3 PPO), ``vecnormalize.pkl`` (the observation normalization),
  ``trajectory.npz`` (a residual swing run's planned swing);
- ``curve.csv`` (and ``curve.png``) and ``evaluation.json``.

:func:`load_run` reads one back (:class:`Run`), :func:`evaluate_run` runs its evaluation
episodes again, :func:`viewer_policy` drives dm_control's viewer with it.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from brachiation_mj.atomic import atomic_path
from brachiation_mj.errors import ParameterError

CONFIG_FILE = "config.json"
POLICY_FILE = "policy.zip"
NORMALIZER_FILE = "vecnormalize.pkl"
TRAJECTORY_FILE = "trajectory.npz"
EVALUATION_FILE = "evaluation.json"
#: A swing run (a batched swing task) or a ladder run (:mod:`brachiation_mj.rl.ladder_env`).
KINDS: tuple[str, ...] = ("swing", "ladder")


def write_json(path: Path, data: dict) -> None:
    """``data`` as indented JSON at ``path``, atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(data, indent=2))


def save_policy(out: Path, model, normalizer) -> dict[str, str | None]:
    """Write ``model`` (SB3) and ``normalizer`` (a VecNormalize, or None) into ``out``; the
    file names as config.json records them (``policy``, ``normalizer``)."""
    with atomic_path(out / POLICY_FILE) as tmp:
        model.save(tmp)
    if normalizer is None:
        return {"policy": POLICY_FILE, "normalizer": None}
    normalizer.training = False
    with atomic_path(out / NORMALIZER_FILE) as tmp:
        normalizer.save(str(tmp))
    return {"policy": POLICY_FILE, "normalizer": NORMALIZER_FILE}


@dataclasses.dataclass(frozen=True)
class Run:
    """A run directory loaded: its config.json, the PPO model, the VecNormalize (or None), and
    for a residual swing run its :class:`~brachiation_mj.rl.residual.FeedForward`."""

    path: Path
    config: dict[str, Any]
    model: Any
    normalizer: Any
    feed_forward: Any = None

    @property
    def kind(self) -> str:
        """The kind of training of the run (its configuration's ``kind``)."""
        return self.config["kind"]

    @property
    def task(self) -> str:
        """The task the run trained on (its configuration's ``task``)."""
        return self.config["task"]

    @property
    def task_kwargs(self) -> dict[str, Any]:
        """The keyword arguments the run's task was built with (a new dict)."""
        return dict(self.config.get("task_kwargs") or {})

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        """Observations (B, n) as the policy saw them in training."""
        return self.normalizer.normalize_obs(obs) if self.normalizer is not None else obs


def _file(run_dir: Path, config: dict, key: str) -> Path:
    name = config.get(key)
    if not isinstance(name, str) or not name:
        raise ParameterError(f"run directory {str(run_dir)!r}: {CONFIG_FILE} names no {key} file")
    path = run_dir / name
    if not path.is_file():
        raise ParameterError(f"run directory {str(run_dir)!r} lacks its {key}: {str(path)!r} not found")
    return path


def read_config(run_dir: str | Path) -> dict[str, Any]:
    """A run directory's config.json, checked to describe a policy (ParameterError naming the
    path otherwise)."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise ParameterError(f"run directory not found: {str(run_dir)!r}")
    path = run_dir / CONFIG_FILE
    if not path.is_file():
        if (run_dir / POLICY_FILE).is_file():
            raise ParameterError(
                f"run directory {str(run_dir)!r} has a policy but no {CONFIG_FILE} "
                f"describing its task ({str(path)!r} not found)"
            )
        raise ParameterError(
            f"{str(run_dir)!r} holds no trained policy: neither "
            f"{str(run_dir / POLICY_FILE)!r} nor {str(path)!r} exists (a run "
            "directory is written by `brachiation-mj train`)"
        )
    try:
        config = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ParameterError(f"{str(path)!r} is not JSON: {exc}") from exc
    if not isinstance(config, dict) or config.get("kind") not in KINDS or "task" not in config:
        raise ParameterError(
            f"{str(path)!r} does not describe a policy (no kind of {', '.join(KINDS)} "
            "and task): a run directory written by `brachiation-mj train`?"
        )
    _file(run_dir, config, "policy")
    return config


def _ladder_probe(config: dict):
    from stable_baselines3.common.vec_env import DummyVecEnv

    from brachiation_mj.rl.ladder_env import ResidualLadder

    bars = int(config["task_kwargs"]["bars"])
    return DummyVecEnv([lambda: ResidualLadder(bars, 0)])


def load_run(run_dir: str | Path) -> Run:
    """The policy of a run directory (module docstring), ready to act; ParameterError naming
    the path where a file is missing."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    run_dir = Path(run_dir)
    config = read_config(run_dir)
    policy_path = _file(run_dir, config, "policy")
    try:
        model = PPO.load(policy_path, device="cpu")
    except Exception as exc:  # SB3 raises what zipfile, torch or pickle raise
        raise ParameterError(f"{str(policy_path)!r} is not a Stable-Baselines3 PPO policy: {exc}") from exc
    feed_forward = None
    if config["kind"] == "ladder":
        probe = _ladder_probe(config)
    else:
        from brachiation_mj.rl.envs import make_env
        from brachiation_mj.rl.sb3_env import SB3VecEnv

        probe = SB3VecEnv(make_env(config["task"], 1, 0, **(config.get("task_kwargs") or {})))
        if config.get("residual"):
            from brachiation_mj.planning.trajectory import Trajectory
            from brachiation_mj.rl.residual import FeedForward

            trajectory = Trajectory.load(_residual_trajectory(run_dir, config))
            feed_forward = FeedForward(trajectory, probe.env.time_limit_s)
    normalizer = None
    if config.get("normalizer"):
        normalizer_path = _file(run_dir, config, "normalizer")
        try:
            normalizer = VecNormalize.load(str(normalizer_path), probe)
        except Exception as exc:  # what pickle raises, or the shapes' check
            raise ParameterError(f"{str(normalizer_path)!r} is not this run's VecNormalize: {exc}") from exc
        normalizer.training = False
    if model.observation_space.shape != probe.observation_space.shape:
        raise ParameterError(
            f"run directory {str(run_dir)!r}: the policy takes observations of shape "
            f"{model.observation_space.shape}, the task {config['task']!r} gives "
            f"{probe.observation_space.shape}"
        )
    probe.close()
    return Run(run_dir, config, model, normalizer, feed_forward)


def _residual_trajectory(run_dir: Path, config: dict) -> Path:
    residual = config["residual"]
    name = residual.get("trajectory") if isinstance(residual, dict) else None
    if not isinstance(name, str):
        raise ParameterError(f"run directory {str(run_dir)!r}: a residual run's {CONFIG_FILE} names no trajectory file")
    path = run_dir / name
    if not path.is_file():
        raise ParameterError(f"run directory {str(run_dir)!r} lacks its planned swing: {str(path)!r} not found")
    return path


def evaluate_run(run: Run, episodes: int, seed: int) -> dict:
    """``run``'s policy on ``episodes`` evaluation episodes, episode k from RandomState(seed + k),
    deterministic actions, the task's own grasp test (a swing run:
    :func:`~brachiation_mj.rl.evaluation.evaluate`; a ladder run:
    :func:`~brachiation_mj.rl.ladder_training.evaluate_ladder`)."""
    if run.kind == "ladder":
        from brachiation_mj.rl.ladder_training import evaluate_ladder

        return evaluate_ladder(run.model, run.normalizer, int(run.task_kwargs["bars"]), episodes, seed=seed)
    from brachiation_mj.rl.evaluation import evaluate

    return evaluate(run.model, run.task, episodes, run.normalizer, run.feed_forward, seed=seed, **run.task_kwargs)


def viewer_policy(run: Run) -> Callable[[Any], Callable[[Any], np.ndarray]]:
    """``env -> policy(time_step) -> action`` running ``run``'s policy in a dm_control
    environment of its task (what :class:`brachiation_mj.render.viewer.Session` calls on
    every (re)start): the observation flattened as in training, the deterministic action,
    residuals added to the feed-forward."""
    if run.kind == "ladder":
        from brachiation_mj.rl.ladder_env import LadderFeedForward, ladder_observation, residual_action

        def ladder_factory(env):
            ff, keys = LadderFeedForward(), sorted(env.observation_spec())

            def policy(time_step) -> np.ndarray:
                feed, t = ff(env)
                obs = ladder_observation(time_step.observation, keys, t)[None]
                action, _ = run.model.predict(run.normalize(obs), deterministic=True)
                return residual_action(feed, action[0])

            return policy

        return ladder_factory
    from brachiation_mj.rl.envs import flat_observation
    from brachiation_mj.rl.residual import FeedForward, applied_actions

    def swing_factory(env):
        ff = run.feed_forward
        if ff is not None:
            ff = FeedForward(ff.trajectory, env.task.time_limit)

        def policy(time_step) -> np.ndarray:
            obs = flat_observation(time_step.observation)[None]
            action, _ = run.model.predict(run.normalize(obs), deterministic=True)
            return applied_actions(action, obs, ff)[0]

        return policy

    return swing_factory
