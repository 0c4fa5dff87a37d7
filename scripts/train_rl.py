"""Train a PPO controller on the batched brachiation environment (extra ``rl``).

    python scripts/train_rl.py --task swing_grasp_rl --seed 0 --minutes 30 --out runs/ppo

Trains Stable-Baselines3's PPO on ``brachiation_mj.suite.batched.make(task, num_envs, seed)``
through :class:`SB3VecEnv` (SB3 2.9 has its own VecEnv API, not gymnasium's VectorEnv),
logs a learning curve, saves the policy and evaluates it. Writes into ``--out`` (each file
atomically): ``curve.csv`` and ``curve.png`` (grasp rate and mean return of the episodes
finished in each logging interval against environment steps), ``policy.zip`` (SB3 PPO),
``vecnormalize.pkl`` (the observation/reward normalization, needed to run the policy),
``evaluation.json`` and ``config.json`` (the hyperparameters, seeds, wall time, load).

Seeds: training env i draws its starts from ``RandomState(1000 * seed + i)`` (i < num_envs
<= 1000); the evaluation runs episode k on a fresh ``RandomState(EVAL_SEED_BASE + k)``,
k = 0..episodes-1 (EVAL_SEED_BASE = 10**6: never a training seed for --seed < 999), with the
deterministic (mean) action. Steps are control steps (2 ms in swing_grasp, 10 ms in
swing_grasp_rl). Progress goes to stderr; the library prints nothing.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

from brachiation_mj.suite import batched
from brachiation_mj.atomic import atomic_path
from brachiation_mj.mjcf.hands import MAX_GRASP_SPEED
from brachiation_mj.robot.params import bar_spacing
from brachiation_mj.suite.swing_rl import shaped_reward
from brachiation_mj.suite.batched import STATUSES

EVAL_SEED_BASE = 10**6
GRASPED = STATUSES.index("grasped")


@dataclasses.dataclass
class Hyperparameters:
    """PPO settings (SB3 names). Defaults: SB3's PPO defaults except where commented."""

    num_envs: int = 64            # batched episodes (SB3 default: 1 env)
    n_steps: int = 64             # steps per env per rollout: 4096 transitions (default 2048)
    batch_size: int = 1024        # (default 64)
    n_epochs: int = 10
    learning_rate: float = 3e-4
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    ent_coef: float = 0.0
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    log_std_init: float = -0.5    # initial action std 0.61 (default 0: std 1)
    net_arch: tuple[int, ...] = (128, 128)  # policy and value MLPs (default 64, 64)
    normalize: bool = True        # VecNormalize of observations and rewards (default: none)
    use_sde: bool = False         # gSDE: state-dependent exploration noise, held sde_sample_freq steps
    sde_sample_freq: int = -1     # -1: one noise matrix per rollout
    reward: str = "task"          # "task" or "potential" (PotentialShaping)
    potential_scale: float = 10.0  # c of the potential c * shaped_reward (reward "potential")
    curriculum: str = "none"      # "none" or "tolerance" (ToleranceCurriculum)


def _sb3():
    try:
        import stable_baselines3  # noqa: F401
    except ImportError as exc:  # pragma: no cover - exercised without the extra
        raise SystemExit("train_rl.py needs the rl extra: pip install 'brachiation_mj[rl]'") from exc


_sb3()
from stable_baselines3 import PPO  # noqa: E402
from stable_baselines3.common.callbacks import BaseCallback  # noqa: E402
from stable_baselines3.common.logger import Logger  # noqa: E402
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper, VecNormalize  # noqa: E402


class FeedForward:
    """The planned swing's feed-forward as supply fractions, from a batch of observations:
    ``TrackingController(trajectory, kp=0, kd=0).voltage(t, q, qd) / supply`` (the planned
    torque through the current drive at the measured joint speeds), t = time_limit - the
    observation's time remaining. With ``--residual`` the policy's action a in [-1, 1]^2 is
    applied as ``clip(feed_forward + RESIDUAL_SCALE * a, -1, 1)``: a residual policy learns a
    correction to the planned swing, not the swing itself."""

    def __init__(self, trajectory, time_limit_s: float):
        from brachiation_mj.control.tracking import TrackingController

        self.controller = TrackingController(trajectory, kp=(0.0, 0.0), kd=(0.0, 0.0))
        self.supply = float(trajectory.motor.rated_voltage)
        self.time_limit_s = time_limit_s

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float64)
        t = self.time_limit_s - obs[:, 13]
        q = np.arctan2(obs[:, 0:3], obs[:, 3:6])
        out = np.empty((obs.shape[0], 2))
        for i in range(obs.shape[0]):
            out[i] = self.controller.voltage(float(t[i]), q[i], obs[i, 6:9]) / self.supply
        return np.clip(out, -1.0, 1.0)


RESIDUAL_SCALE = 0.5


def applied_actions(actions: np.ndarray, obs: np.ndarray, feed_forward: FeedForward | None):
    """The supply fractions sent to the environment for the policy's ``actions``."""
    a = np.asarray(actions, dtype=np.float64).reshape(obs.shape[0], -1)
    if feed_forward is None:
        return a
    return np.clip(feed_forward(obs) + RESIDUAL_SCALE * np.clip(a, -1.0, 1.0), -1.0, 1.0)


class SB3VecEnv(VecEnv):
    """A :class:`brachiation_mj.suite.batched.BrachiationVectorEnv` with SB3's VecEnv API.

    SB3 resets an environment in the step that ends its episode: the returned observation is
    the next episode's first, the last one is ``infos[i]["terminal_observation"]``,
    ``infos[i]["TimeLimit.truncated"]`` marks the time limit. The adapter resets ended
    environments at once (``reset_mask``), so the vector env's next-step autoreset never runs.
    Each finished episode adds ``infos[i]["episode"]`` (``r`` return, ``l`` steps, ``t`` wall
    s), ``infos[i]["is_success"]`` (a grasp) and ``infos[i]["status"]`` (the outcome), and is
    appended to :attr:`episodes` as (return, length, status name). With ``feed_forward``
    the actions are residuals to it (:func:`applied_actions`).
    """

    def __init__(self, env: batched.BrachiationVectorEnv, feed_forward: FeedForward | None = None):
        self.env = env
        self.feed_forward = feed_forward
        self._obs = None
        super().__init__(env.num_envs, env.single_observation_space, env.single_action_space)
        self._actions = None
        self._return = np.zeros(self.num_envs)
        self._length = np.zeros(self.num_envs, dtype=np.int64)
        self._start = time.perf_counter()
        self.episodes: list[tuple[float, int, str]] = []

    def seed(self, seed: int | None = None):
        """SB3's seeding (``PPO(seed=s)`` calls it): env i's next reset reseeds it with
        ``1000 * s + i``, the script's convention (SB3's own would be ``s + i``)."""
        if seed is None:
            return super().seed(seed)
        self._seeds = [1000 * int(seed) + i for i in range(self.num_envs)]
        return self._seeds

    def reset(self) -> np.ndarray:
        seed = None
        if any(s is not None for s in self._seeds):
            seed = [int(s) for s in self._seeds]
        obs, _ = self.env.reset(seed=seed)
        self._obs = obs
        self._reset_seeds()
        self._return[:] = 0.0
        self._length[:] = 0
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = applied_actions(actions, self._obs, self.feed_forward)

    def step_wait(self):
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
                    "episode": {"r": float(self._return[i]), "l": int(self._length[i]),
                                "t": round(time.perf_counter() - self._start, 6)},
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
        self.env.close()

    def get_attr(self, attr_name, indices=None):
        return [getattr(self.env, attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name, value, indices=None) -> None:
        raise AttributeError("the batched environment has no per-env attributes to set")

    def env_method(self, method_name, *method_args, indices=None, **method_kwargs):
        raise AttributeError("the batched environment has no per-env methods")

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False for _ in self._get_indices(indices)]


class SuiteVectorEnv:
    """B dm_control environments ``suite.load("brachiation", task, task_kwargs={"random":
    seed + i, **task_kwargs})`` with the interface of
    :class:`~brachiation_mj.suite.batched.BrachiationVectorEnv` that :class:`SB3VecEnv` and
    :func:`evaluate` use (flat float32 observations in the order of ``OBSERVATION_LAYOUT``,
    ``info["status"]``, ``reset(options={"reset_mask": ...})``), stepped one after another
    in Python: for the task options the batched environment does not have (``randomize``).
    Terminated = discount 0, truncated = the time limit, as the batched environment."""

    render_mode = None

    def __init__(self, task: str, num_envs: int, seed: int, **task_kwargs):
        import gymnasium

        from brachiation_mj import suite

        self.num_envs = num_envs
        self.envs = [suite.load("brachiation", task, task_kwargs={"random": seed + i, **task_kwargs})
                     for i in range(num_envs)]
        first = self.envs[0].task
        self.time_limit_s = first.time_limit
        self.single_observation_space = gymnasium.spaces.Box(
            -np.inf, np.inf, shape=(batched.OBSERVATION_SIZE,), dtype=np.float32)
        self.single_action_space = gymnasium.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self._obs = np.zeros((num_envs, batched.OBSERVATION_SIZE), dtype=np.float32)
        self._status = np.zeros(num_envs, dtype=np.int8)

    # the grasp test, read and set as the batched environment's attributes (ToleranceCurriculum
    # sets them): each set reaches every task (SwingGrasp.set_grasp_test)
    @property
    def capture_radius_m(self) -> float:
        return self.envs[0].task.capture_radius

    @capture_radius_m.setter
    def capture_radius_m(self, value: float) -> None:
        for env in self.envs:
            env.task.set_grasp_test(value, env.task.max_grasp_speed)

    @property
    def max_grasp_speed_mps(self) -> float:
        return self.envs[0].task.max_grasp_speed

    @max_grasp_speed_mps.setter
    def max_grasp_speed_mps(self, value: float) -> None:
        for env in self.envs:
            env.task.set_grasp_test(env.task.capture_radius, value)

    @staticmethod
    def _flat(observation) -> np.ndarray:
        return np.concatenate([np.asarray(observation[k], dtype=np.float64).ravel()
                               for k, _ in batched.OBSERVATION_LAYOUT]).astype(np.float32)

    def reset(self, *, seed=None, options=None):
        mask = (options or {}).get("reset_mask")
        ids = range(self.num_envs) if mask is None else np.flatnonzero(mask).tolist()
        for i in ids:
            env = self.envs[i]
            if seed is not None:
                env.task.reseed(seed[i] if isinstance(seed, (list, tuple, np.ndarray)) else seed + i)
            self._obs[i] = self._flat(env.reset().observation)
            self._status[i] = STATUSES.index("running")
        return self._obs.copy(), {"status": self._status.copy()}

    def step(self, actions):
        B = self.num_envs
        rewards = np.zeros(B)
        terminated = np.zeros(B, dtype=bool)
        truncated = np.zeros(B, dtype=bool)
        for i, env in enumerate(self.envs):
            ts = env.step(np.asarray(actions[i], dtype=np.float64))
            self._obs[i] = self._flat(ts.observation)
            rewards[i] = ts.reward
            status = env.task.outcome.status
            self._status[i] = STATUSES.index(status)
            if ts.last():
                terminated[i] = ts.discount == 0.0
                truncated[i] = not terminated[i]
        return self._obs.copy(), rewards, terminated, truncated, {"status": self._status.copy()}

    def close(self) -> None:
        self.envs = []


def make_env(task: str, num_envs: int, seed: int, nthread: int | None = None, **task_kwargs):
    """The batched environment, or :class:`SuiteVectorEnv` for ``randomize``."""
    if task_kwargs.get("randomize") is not None:
        return SuiteVectorEnv(task, num_envs, seed, **task_kwargs)
    return batched.make(task, num_envs=num_envs, seed=seed, nthread=nthread, **task_kwargs)


def potential(obs: np.ndarray, scale: float, max_grasp_speed_mps: float = MAX_GRASP_SPEED) -> np.ndarray:
    """Phi(s) = scale * (0.5 far + 0.5 near * slow) of hook2_tip's distance to bar_target and
    its speed, read from the flat observations (B, 14): swing_grasp_rl's step reward
    (:func:`~brachiation_mj.suite.swing_rl.shaped_reward`, not grasped) used as a potential."""
    obs = np.asarray(obs, dtype=np.float64).reshape(-1, 14)
    distance = np.hypot(obs[:, 9], obs[:, 10])
    speed = np.hypot(obs[:, 11], obs[:, 12])
    return scale * shaped_reward(distance, speed, False, 0.0, reward_margin_m=2.0 * bar_spacing(),
                                 max_grasp_speed_mps=max_grasp_speed_mps)


def shaped_rewards(reward, grasped, terminated, phi, phi_next, gamma: float) -> np.ndarray:
    """Potential-based shaping (Ng, Harada and Russell 1999) on the sparse grasp reward:
    ``r' = r_grasp + gamma * Phi(s') - Phi(s)``, Phi of an absorbing (terminated) state 0.
    ``r_grasp`` is the task's reward on the grasp step (1 + the decisions left), else 0, so
    the per-step terms that paid an agent for hovering beside the bar are gone: over an
    episode the shaping sums to ``gamma^T Phi(s_T) - Phi(s_0)``, and an optimal policy of the
    shaped reward is an optimal policy of the sparse one."""
    sparse = np.where(grasped, reward, 0.0)
    return sparse + gamma * np.where(terminated, 0.0, phi_next) - phi


class PotentialShaping(VecEnvWrapper):
    """The rewards of an :class:`SB3VecEnv` replaced by :func:`shaped_rewards` (training only:
    the curve, the episode returns of :attr:`SB3VecEnv.episodes` and the evaluation are the
    task's). At a time limit s' is the episode's last observation (the env is reset in the
    same step), which SB3 bootstraps from."""

    def __init__(self, venv: VecEnv, gamma: float, scale: float):
        super().__init__(venv)
        self.gamma, self.scale = gamma, scale
        self._phi = None

    def reset(self) -> np.ndarray:
        obs = self.venv.reset()
        self._phi = potential(obs, self.scale)
        return obs

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        last = obs.copy()
        terminated = np.zeros(len(dones), dtype=bool)
        grasped = np.zeros(len(dones), dtype=bool)
        for i in np.flatnonzero(dones).tolist():
            last[i] = infos[i]["terminal_observation"]
            terminated[i] = not infos[i]["TimeLimit.truncated"]
            grasped[i] = infos[i]["is_success"]
        shaped = shaped_rewards(rewards, grasped, terminated, self._phi,
                                potential(last, self.scale), self.gamma)
        self._phi = potential(obs, self.scale)  # the next episode's first state where reset
        return obs, shaped.astype(np.float32), dones, infos


class ToleranceCurriculum(BaseCallback):
    """A curriculum on the grasp test: training starts with a capture radius of
    ``START_RADIUS_M`` and a grasp speed of ``START_SPEED_MPS``; whenever the training
    episodes of the last ``window`` reach ``promote`` grasps, both move a ``step`` fraction
    (geometrically) towards the task's own limits (5 mm, 0.2 m/s), which they reach in
    ``levels`` steps. The evaluation always uses the task's limits."""

    START_RADIUS_M = 0.02
    START_SPEED_MPS = 1.0

    def __init__(self, venv: SB3VecEnv, window: int = 256, promote: float = 0.5, levels: int = 6):
        super().__init__()
        self.venv, self.window, self.promote, self.levels = venv, window, promote, levels
        env = venv.env
        self.final = (env.capture_radius_m, env.max_grasp_speed_mps)
        self.level = 0
        self._since = 0
        self.history: list[tuple[int, int, float, float]] = []
        self._apply()

    def _apply(self) -> None:
        f = self.level / self.levels
        radius = self.START_RADIUS_M * (self.final[0] / self.START_RADIUS_M) ** f
        speed = self.START_SPEED_MPS * (self.final[1] / self.START_SPEED_MPS) ** f
        self.venv.env.capture_radius_m, self.venv.env.max_grasp_speed_mps = radius, speed
        self.history.append((self.num_timesteps, self.level, radius, speed))
        self._since = len(self.venv.episodes)

    def _on_step(self) -> bool:
        recent = self.venv.episodes[self._since:]
        if self.level < self.levels and len(recent) >= self.window:
            rate = sum(s == "grasped" for _, _, s in recent[-self.window:]) / self.window
            if rate >= self.promote:
                self.level += 1
                self._apply()
        return True


class CurveLogger(BaseCallback):
    """Every ``interval`` steps: the grasp rate and mean return of the episodes finished
    since the last row; rewrites curve.csv and curve.png atomically; stops at the deadline."""

    FIELDS = ("steps", "wall_s", "episodes", "success_rate", "mean_return", "mean_length",
              "capture_radius_m", "max_grasp_speed_mps")

    def __init__(self, venv: SB3VecEnv, out: Path, interval: int, deadline: float,
                 title: str):
        super().__init__()
        self.venv, self.out, self.interval, self.deadline = venv, out, interval, deadline
        self.title = title
        self.rows: list[dict] = []
        self._seen = 0
        self._next = interval
        self._t0 = time.perf_counter()

    def _on_step(self) -> bool:
        now = time.perf_counter()
        over = now >= self.deadline
        if self.num_timesteps >= self._next or over:
            self._next += self.interval
            self.log_row()
        return not over

    def log_row(self) -> None:
        new = self.venv.episodes[self._seen:]
        self._seen = len(self.venv.episodes)
        if not new:
            return
        row = {
            "steps": self.num_timesteps,
            "wall_s": round(time.perf_counter() - self._t0, 3),
            "episodes": len(new),
            "success_rate": sum(s == "grasped" for _, _, s in new) / len(new),
            "mean_return": float(np.mean([r for r, _, _ in new])),
            "mean_length": float(np.mean([n for _, n, _ in new])),
            "capture_radius_m": self.venv.env.capture_radius_m,
            "max_grasp_speed_mps": self.venv.env.max_grasp_speed_mps,
        }
        self.rows.append(row)
        print(f"[train_rl] steps {row['steps']:>9d}  {row['wall_s']:7.0f} s  grasp "
              f"{row['success_rate']:6.1%}  return {row['mean_return']:8.2f}", file=sys.stderr)
        write_curve(self.rows, self.out, self.title)


def write_curve(rows: list[dict], out: Path, title: str) -> None:
    """curve.csv and curve.png in ``out``, each written to a temporary name and renamed."""
    with atomic_path(out / "curve.csv") as tmp, open(tmp, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=CurveLogger.FIELDS)
        writer.writeheader()
        writer.writerows(rows)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps = np.array([r["steps"] for r in rows], dtype=float)
    fig, ax = plt.subplots(figsize=(7, 4), constrained_layout=True)
    ax.plot(steps, [100 * r["success_rate"] for r in rows], color="C0")
    ax.set_xlabel("environment steps (control steps)")
    ax.set_ylabel("grasps in the interval's episodes (%)", color="C0")
    ax.set_ylim(-2, 102)
    ax2 = ax.twinx()
    ax2.plot(steps, [r["mean_return"] for r in rows], color="C1")
    ax2.set_ylabel("mean episode return", color="C1")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    with atomic_path(out / "curve.png") as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)


def run_label(config: dict, evaluation: dict) -> str:
    """A run's legend entry from its config.json and evaluation.json."""
    scratch = config.get("residual", "none (from scratch)") == "none (from scratch)"
    hp = config["hyperparameters"]
    parts = ["from scratch" if scratch else "residual"]
    if hp.get("reward", "task") == "potential":
        parts.append("potential")
    if hp.get("use_sde"):
        parts.append("gSDE")
    if hp.get("curriculum", "none") != "none":
        parts.append("curriculum")
    randomize = config.get("task_kwargs", {}).get("randomize")
    task = config["task"] + (f" ({randomize})" if randomize else "")
    return (f"{task}, {' + '.join(parts)}, seed {config['seed']}: "
            f"{config['wall_s'] / 60:.0f} min, eval {100 * evaluation['success_rate']:.0f} % "
            f"of {evaluation['episodes']}, load {config['load_average_before'].split()[0]}")


def plot_runs(runs: list[Path], out_png: Path) -> None:
    """The grasp rate of several runs' curve.csv against steps, in one PNG (atomic); each
    run labelled by its config.json (task, residual or not, options, seed, wall time). Rows
    trained with a looser grasp test than the task's (the curriculum) are drawn dotted."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 4.6 + 0.18 * len(runs)), layout="constrained")
    for k, run in enumerate(runs):
        rows = list(csv.DictReader(open(run / "curve.csv")))
        config = json.loads((run / "config.json").read_text())
        ev = json.loads((run / "evaluation.json").read_text())
        label = run_label(config, ev)
        steps = np.array([int(r["steps"]) for r in rows])
        rate = np.array([100 * float(r["success_rate"]) for r in rows])
        ret = np.array([float(r["mean_return"]) for r in rows])
        radius = np.array([float(r.get("capture_radius_m") or "nan") for r in rows])
        loose = radius > min(radius.min(), 0.005) + 1e-12  # NaN (older curves): not loose
        color = f"C{k}"
        ax.plot(steps, rate, color=color, label=label, lw=1.4)
        ax2.plot(steps, ret, color=color, lw=1.4)
        if loose.any():
            last = int(np.flatnonzero(loose)[-1]) + 1
            ax.plot(steps[:last + 1], rate[:last + 1], color="white", lw=1.6, ls=(0, (1, 2)))
    ax.set_xlabel("environment steps (10 ms control steps)")
    ax.set_ylabel("grasps among the training episodes of the interval (%)")
    ax.set_ylim(-2, 102)
    ax.axhline(90, color="gray", lw=0.8, ls="--")
    ax2.set_xlabel("environment steps (10 ms control steps)")
    ax2.set_ylabel("mean episode return (the task's reward)")
    fig.legend(*ax.get_legend_handles_labels(), fontsize=8, loc="outside lower center")
    for a in (ax, ax2):
        a.grid(alpha=0.3)
    fig.suptitle(f"PPO (stable-baselines3), {os.cpu_count()} CPUs shared (1-min load average at "
                 "the start of each run); dotted: grasp test looser than the task's (curriculum)",
                 fontsize=9)
    with atomic_path(out_png) as tmp:
        fig.savefig(tmp, format="png", dpi=100)
    plt.close(fig)


def evaluate(model, task: str, episodes: int, normalizer: VecNormalize | None,
             feed_forward: FeedForward | None = None, **task_kwargs) -> dict:
    """``episodes`` episodes, episode k from RandomState(EVAL_SEED_BASE + k), deterministic
    actions; per episode the status, return, and hook2_tip's closest approach to bar_target
    (distance, and speed there) -- what a failed grasp missed by."""
    env = make_env(task, episodes, EVAL_SEED_BASE, **task_kwargs)
    obs, _ = env.reset()
    done = np.zeros(episodes, dtype=bool)
    status = np.zeros(episodes, dtype=np.int64)
    ret = np.zeros(episodes)
    closest = np.full(episodes, np.inf)
    speed_there = np.full(episodes, np.nan)
    steps = np.zeros(episodes, dtype=np.int64)
    while not done.all():
        x = normalizer.normalize_obs(obs) if normalizer is not None else obs
        action, _ = model.predict(x, deterministic=True)
        obs, reward, terminated, truncated, info = env.step(applied_actions(action, obs, feed_forward))
        live = ~done
        ret[live] += reward[live]
        steps[live] += 1
        distance = np.hypot(obs[:, 9], obs[:, 10])
        speed = np.hypot(obs[:, 11], obs[:, 12])
        closer = live & (distance < closest)
        closest[closer] = distance[closer]
        speed_there[closer] = speed[closer]
        ended = live & (terminated | truncated)
        status[ended] = info["status"][ended]
        done |= ended
    env.close()
    names = [STATUSES[int(s)] for s in status]
    failures: dict[str, int] = {}
    for n in names:
        if n != "grasped":
            failures[n] = failures.get(n, 0) + 1
    return {
        "task": task, "task_kwargs": task_kwargs, "episodes": episodes,
        "seeds": f"RandomState({EVAL_SEED_BASE} + k), k = 0..{episodes - 1}",
        "success_rate": names.count("grasped") / episodes,
        "failures": failures,
        "mean_return": float(ret.mean()),
        "closest_distance_m": {"median": float(np.median(closest)), "min": float(closest.min())},
        "speed_at_closest_mps": {"median": float(np.median(speed_there))},
        "episodes_detail": [
            {"seed": EVAL_SEED_BASE + k, "status": names[k], "return": float(ret[k]),
             "steps": int(steps[k]), "closest_distance_m": float(closest[k]),
             "speed_at_closest_mps": float(speed_there[k])}
            for k in range(episodes)
        ],
    }


def evaluate_reference(trajectory, task: str, episodes: int, controller: str = "tvlqr",
                       **task_kwargs) -> dict:
    """The planned swing tracked by ``controller`` (tvlqr or pd) on the evaluation episodes
    (RandomState(EVAL_SEED_BASE + k)): the controller reads the *observation* (angles from
    ``orientations``, ``velocity``, the time from ``time_remaining``), what the policy sees --
    with ``randomize`` the encoders' readings -- once per control step of ``task``."""
    from brachiation_mj import suite
    from brachiation_mj.control.choice import make as make_controller

    ctrl = make_controller(controller, trajectory, motor=trajectory.motor)
    supply = float(trajectory.motor.rated_voltage)
    names, times, speeds = [], [], []
    for k in range(episodes):
        env = suite.load("brachiation", task, task_kwargs={"random": EVAL_SEED_BASE + k,
                                                            **task_kwargs})
        ts = env.reset()
        ctrl.reset()
        while not ts.last():
            o = ts.observation
            q = np.arctan2(o["orientations"][:3], o["orientations"][3:])
            t = env.task.time_limit - float(o["time_remaining"][0])
            ts = env.step(np.clip(np.asarray(ctrl.voltage(t, q, o["velocity"])) / supply, -1, 1))
        out = env.task.outcome
        names.append(out.status)
        if out.grasped:
            times.append(out.time_s)
            speeds.append(out.impact_speed_mps)
    failures: dict[str, int] = {}
    for n in names:
        if n != "grasped":
            failures[n] = failures.get(n, 0) + 1
    return {"task": task, "task_kwargs": task_kwargs, "controller": controller,
            "episodes": episodes,
            "seeds": f"RandomState({EVAL_SEED_BASE} + k), k = 0..{episodes - 1}",
            "success_rate": names.count("grasped") / episodes, "failures": failures,
            "grasp_time_s": times, "impact_speed_mps": speeds,
            "statuses": names}


def _load() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:  # pragma: no cover
        return "unknown"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--task", default="swing_grasp_rl", choices=batched.TASKS)
    parser.add_argument("--seed", type=int, default=0, help="0..998 (training seeds 1000*seed+i)")
    parser.add_argument("--steps", type=int, default=50_000_000, help="environment steps budget")
    parser.add_argument("--minutes", type=float, default=30.0, help="wall-clock training budget")
    parser.add_argument("--out", type=Path, default=Path("runs/ppo"))
    parser.add_argument("--num-envs", type=int, default=Hyperparameters.num_envs)
    parser.add_argument("--n-steps", type=int, default=Hyperparameters.n_steps)
    parser.add_argument("--batch-size", type=int, default=Hyperparameters.batch_size)
    parser.add_argument("--log-std-init", type=float, default=Hyperparameters.log_std_init)
    parser.add_argument("--gamma", type=float, default=Hyperparameters.gamma)
    parser.add_argument("--ent-coef", type=float, default=Hyperparameters.ent_coef)
    parser.add_argument("--use-sde", action="store_true", help="gSDE exploration (Raffin et al. 2021)")
    parser.add_argument("--sde-sample-freq", type=int, default=Hyperparameters.sde_sample_freq)
    parser.add_argument("--reward", choices=("task", "potential"), default=Hyperparameters.reward,
                        help="potential: the sparse grasp reward plus potential-based shaping")
    parser.add_argument("--potential-scale", type=float, default=Hyperparameters.potential_scale)
    parser.add_argument("--curriculum", choices=("none", "tolerance"),
                        default=Hyperparameters.curriculum,
                        help="tolerance: start with a loose grasp test (ToleranceCurriculum)")
    parser.add_argument("--randomize", choices=("realistic", "nominal"), default=None,
                        help="task_kwargs randomize (a scenario per episode; dm_control envs "
                             "stepped in Python, SuiteVectorEnv)")
    parser.add_argument("--nthread", type=int, default=None,
                        help="threads of the batched environment (default: the CPUs)")
    parser.add_argument("--eval-episodes", type=int, default=100)
    parser.add_argument("--log-every", type=int, default=50_000, help="steps per curve row")
    parser.add_argument("--threads", type=int, default=1, help="torch threads")
    parser.add_argument("--residual", action="store_true",
                        help="act as a residual to the planned swing's feed-forward (FeedForward)")
    parser.add_argument("--trajectory", type=Path, default=None,
                        help="planned swing (.npz) for --residual; default: collocation.solve(T='auto')")
    parser.add_argument("--reference", choices=("tvlqr", "pd"), default=None,
                        help="only evaluate the planned swing tracked by this controller on the "
                             "evaluation episodes (evaluate_reference), no training")
    parser.add_argument("--plot", type=Path, nargs="+", default=None, metavar="RUN_DIR",
                        help="only plot these runs' curves into --plot-out, no training")
    parser.add_argument("--plot-out", type=Path, default=Path("docs/rl_learning_curve.png"))
    args = parser.parse_args(argv)
    if args.plot:
        plot_runs(args.plot, args.plot_out)
        return 0
    if args.reference:
        from brachiation_mj.planning.trajectory import Trajectory
        from brachiation_mj.planning import collocation

        trajectory = (Trajectory.load(args.trajectory) if args.trajectory is not None
                      else collocation.solve(T="auto").trajectory)
        kwargs = {} if args.randomize is None else {"randomize": args.randomize}
        result = evaluate_reference(trajectory, args.task, args.eval_episodes, args.reference,
                                    **kwargs)
        args.out.mkdir(parents=True, exist_ok=True)
        with atomic_path(args.out / f"reference_{args.reference}.json") as tmp:
            tmp.write_text(json.dumps(result, indent=2))
        print(json.dumps({k: result[k] for k in ("task", "task_kwargs", "controller", "episodes",
                                                 "success_rate", "failures")}, indent=2))
        return 0
    if not 0 <= args.seed <= 998:
        parser.error(f"--seed must be in 0..998, got {args.seed}")
    if not 1 <= args.num_envs <= 1000:
        parser.error(f"--num-envs must be in 1..1000, got {args.num_envs}")
    for name in ("steps", "n_steps", "batch_size", "eval_episodes", "log_every", "threads"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}")
    if not (math.isfinite(args.minutes) and args.minutes > 0):
        parser.error(f"--minutes must be a positive number, got {args.minutes}")

    import torch

    torch.set_num_threads(args.threads)
    hp = Hyperparameters(num_envs=args.num_envs, n_steps=args.n_steps, batch_size=args.batch_size,
                         log_std_init=args.log_std_init, gamma=args.gamma, ent_coef=args.ent_coef,
                         use_sde=args.use_sde, sde_sample_freq=args.sde_sample_freq,
                         reward=args.reward, potential_scale=args.potential_scale,
                         curriculum=args.curriculum)
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    load_before = _load()
    task_kwargs = {} if args.randomize is None else {"randomize": args.randomize}
    base = make_env(args.task, hp.num_envs, 1000 * args.seed, nthread=args.nthread, **task_kwargs)
    feed_forward = None
    if args.residual:
        from brachiation_mj.planning.trajectory import Trajectory

        if args.trajectory is not None:
            trajectory = Trajectory.load(args.trajectory)
        else:
            from brachiation_mj.planning import collocation

            print("[train_rl] planning the swing (collocation.solve(T='auto'))", file=sys.stderr)
            trajectory = collocation.solve(T="auto").trajectory
        feed_forward = FeedForward(trajectory, base.time_limit_s)
    venv = SB3VecEnv(base, feed_forward)
    train_env = venv
    if hp.reward == "potential":
        train_env = PotentialShaping(venv, hp.gamma, hp.potential_scale)
    if hp.normalize:
        train_env = VecNormalize(train_env, norm_obs=True, norm_reward=True, gamma=hp.gamma)
    model = PPO(
        "MlpPolicy", train_env, n_steps=hp.n_steps, batch_size=hp.batch_size,
        n_epochs=hp.n_epochs, learning_rate=hp.learning_rate, gamma=hp.gamma,
        gae_lambda=hp.gae_lambda, clip_range=hp.clip_range, ent_coef=hp.ent_coef,
        vf_coef=hp.vf_coef, max_grad_norm=hp.max_grad_norm, seed=args.seed, device="cpu",
        use_sde=hp.use_sde, sde_sample_freq=hp.sde_sample_freq,
        policy_kwargs={"log_std_init": hp.log_std_init,
                       "net_arch": {"pi": list(hp.net_arch), "vf": list(hp.net_arch)}},
    )
    # SB3's own logger would make an empty SB3-<date> directory in the system's temp directory
    # at every run; this script keeps its own record (the curve and the evaluation in ``out``)
    model.set_logger(Logger(folder=None, output_formats=[]))
    t0 = time.perf_counter()
    title = (f"PPO{' (residual to the planned feed-forward)' if args.residual else ''} on "
             f"{args.task}, seed {args.seed}, {hp.num_envs} envs "
             f"(load {load_before})")
    logger = CurveLogger(venv, out, args.log_every, t0 + 60.0 * args.minutes, title)
    callbacks = [logger]
    curriculum = None
    if hp.curriculum == "tolerance":
        curriculum = ToleranceCurriculum(venv)
        callbacks.insert(0, curriculum)
    model.learn(total_timesteps=args.steps, callback=callbacks)
    logger.log_row()
    wall = time.perf_counter() - t0
    load_after = _load()
    with atomic_path(out / "policy.zip") as tmp:
        model.save(tmp)
    normalizer = train_env if hp.normalize else None
    if normalizer is not None:
        normalizer.training = False
        with atomic_path(out / "vecnormalize.pkl") as tmp:
            normalizer.save(str(tmp))
    print(f"[train_rl] trained {model.num_timesteps} steps in {wall:.0f} s; evaluating "
          f"{args.eval_episodes} episodes", file=sys.stderr)
    result = evaluate(model, args.task, args.eval_episodes, normalizer, feed_forward,
                      **task_kwargs)
    config = {
        "task": args.task, "task_kwargs": task_kwargs, "seed": args.seed,
        "algorithm": "PPO (stable-baselines3)",
        "residual": (f"clip(feed_forward + {RESIDUAL_SCALE} * action, -1, 1), feed-forward of "
                     "the planned swing" if args.residual else "none (from scratch)"),
        "hyperparameters": dataclasses.asdict(hp), "steps_trained": int(model.num_timesteps),
        "wall_s": round(wall, 1), "budget_minutes": args.minutes, "budget_steps": args.steps,
        "training_seeds": f"RandomState(1000 * {args.seed} + i), i = 0..{hp.num_envs - 1}",
        "evaluation_seeds": result["seeds"], "load_average_before": load_before,
        "load_average_after": load_after, "cpus": os.cpu_count(), "torch_threads": args.threads,
        "env_threads": args.nthread,
    }
    if curriculum is not None:
        config["curriculum_levels"] = [
            {"steps": n, "level": k, "capture_radius_m": r, "max_grasp_speed_mps": v}
            for n, k, r, v in curriculum.history]
    with atomic_path(out / "config.json") as tmp:
        tmp.write_text(json.dumps(config, indent=2))
    with atomic_path(out / "evaluation.json") as tmp:
        tmp.write_text(json.dumps(result, indent=2))
    print(json.dumps({k: v for k, v in result.items() if k != "episodes_detail"}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
