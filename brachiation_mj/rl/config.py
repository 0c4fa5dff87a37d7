"""A training run's options: PPO's hyperparameters and the run's task, budget, seeds and outputs."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from brachiation_mj.checks import check_choice, check_int, check_number, check_positive, check_seed

#: The rewards a swing run can train on: the task's, or its grasp reward plus potential-based
#: shaping (:class:`~brachiation_mj.rl.shaping.PotentialShaping`).
REWARDS: tuple[str, ...] = ("task", "potential")
#: The curricula: none, or :class:`~brachiation_mj.rl.curriculum.ToleranceCurriculum`.
CURRICULA: tuple[str, ...] = ("none", "tolerance")
#: The scenarios a run can draw per episode (``randomize``), or None for the nominal task.
RANDOMIZE: tuple[str, ...] = ("realistic", "nominal")
#: The first evaluation episode's seed: episode k starts from RandomState(EVAL_SEED_BASE + k).
EVAL_SEED_BASE: int = 10**6
#: The largest training seed: env i of seed s starts from RandomState(1000 s + i), i < 1000,
#: and the evaluation's RandomState(10**6 + k) is never a training seed.
MAX_TRAIN_SEED: int = 998
#: The most batched episodes a run trains on (env i's seed 1000 s + i stays below the next seed's).
MAX_NUM_ENVS: int = 1000


@dataclasses.dataclass(frozen=True)
class Hyperparameters:
    """PPO settings (SB3 names). Defaults: SB3's PPO defaults except where commented."""

    num_envs: int = 64  # batched episodes (SB3 default: 1 env)
    n_steps: int = 64  # steps per env per rollout: 4096 transitions (default 2048)
    batch_size: int = 1024  # (default 64)
    n_epochs: int = 10
    learning_rate: float = 3e-4
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    ent_coef: float = 0.0
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    log_std_init: float = -0.5  # initial action std 0.61 (default 0: std 1)
    net_arch: tuple[int, ...] = (128, 128)  # policy and value MLPs (default 64, 64)
    normalize: bool = True  # VecNormalize of observations and rewards (default: none)
    use_sde: bool = False  # gSDE: state-dependent exploration noise, held sde_sample_freq steps
    sde_sample_freq: int = -1  # -1: one noise matrix per rollout
    reward: str = "task"  # REWARDS: "task" or "potential" (PotentialShaping)
    potential_scale: float = 10.0  # c of the potential c * shaped_reward (reward "potential")
    curriculum: str = "none"  # CURRICULA: "none" or "tolerance" (ToleranceCurriculum)

    def __post_init__(self) -> None:
        check_int("num_envs", self.num_envs, low=1, high=MAX_NUM_ENVS)
        for name in ("n_steps", "batch_size", "n_epochs"):
            check_int(name, getattr(self, name), low=1)
        check_positive("learning_rate", self.learning_rate)
        check_number("gamma", self.gamma, low=0.0, high=1.0)
        check_number("log_std_init", self.log_std_init)
        check_choice("reward", self.reward, REWARDS)
        check_choice("curriculum", self.curriculum, CURRICULA)
        check_positive("potential_scale", self.potential_scale)


@dataclasses.dataclass(frozen=True)
class TrainConfig:
    """A PPO run on a batched swing task (:func:`brachiation_mj.rl.training.train`).

    ``seed``: training env i starts from ``RandomState(1000 * seed + i)`` and PPO's own
    random numbers from ``seed``. The run stops at ``steps`` environment (control) steps or
    after ``minutes`` of wall time, whichever comes first. ``residual``: act as a residual to
    the planned swing's feed-forward (``trajectory``, a saved .npz; None: the least-effort
    swing, solved first). ``randomize``: a scenario drawn per episode (dm_control envs
    stepped in Python). ``nthread``: the batched env's threads (None: the CPUs);
    ``threads``: torch's. ``log_every``: steps per curve row.
    """

    out: Path
    task: str = "swing_grasp_rl"
    seed: int = 0
    steps: int = 50_000_000
    minutes: float = 30.0
    hyperparameters: Hyperparameters = Hyperparameters()
    residual: bool = False
    trajectory: Path | None = None
    randomize: str | None = None
    nthread: int | None = None
    eval_episodes: int = 100
    log_every: int = 50_000
    threads: int = 1

    def __post_init__(self) -> None:
        from brachiation_mj.rl.envs import TASKS

        check_choice("task", self.task, TASKS)
        check_int("seed", self.seed, low=0, high=MAX_TRAIN_SEED)
        for name in ("steps", "eval_episodes", "log_every", "threads"):
            check_int(name, getattr(self, name), low=1)
        check_positive("minutes", self.minutes)
        if self.randomize is not None:
            check_choice("randomize", self.randomize, RANDOMIZE)
        if self.nthread is not None:
            check_int("nthread", self.nthread, low=1)

    @property
    def task_kwargs(self) -> dict[str, str]:
        """The task's options beyond its seed (``randomize`` where given)."""
        return {} if self.randomize is None else {"randomize": self.randomize}


@dataclasses.dataclass(frozen=True)
class LadderConfig:
    """A residual PPO run on the ladder's first swings
    (:func:`brachiation_mj.rl.ladder_training.train_ladder`): ``bars`` bars, training env i
    seeded ``seed + i`` (SB3's seeding of a DummyVecEnv), ``minutes`` of wall time."""

    out: Path
    bars: int = 4
    seed: int = 0
    minutes: float = 10.0
    num_envs: int = 16
    n_steps: int = 256
    gamma: float = 0.995
    log_std_init: float = -1.0
    eval_episodes: int = 50
    reward: str = "task"

    def __post_init__(self) -> None:
        check_int("bars", self.bars, low=3)
        check_seed("seed", self.seed)
        check_positive("minutes", self.minutes)
        for name in ("num_envs", "n_steps", "eval_episodes"):
            check_int(name, getattr(self, name), low=1)
        check_number("gamma", self.gamma, low=0.0, high=1.0)
        check_number("log_std_init", self.log_std_init)
        check_choice("reward", self.reward, REWARDS)
