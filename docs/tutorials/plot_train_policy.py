# ruff: noqa: E402  (a tutorial imports each part where it is introduced)
"""
Train and evaluate a policy
===========================

Proximal Policy Optimization (Stable-Baselines3's ``PPO``) on ``swing_grasp_rl``, the variant of
the swing task made for learning (a 10 ms control step and a shaped reward), through its
Gymnasium id, then an evaluation on held-out seeds.

Needs the ``rl`` extra (``pip install 'brachiation_mj[rl]'``, with a CPU build of PyTorch
installed first). The budget here is small: the page shows the mechanics, not a trained
policy. The recipes that do learn the grasp (potential-based shaping, gSDE, a curriculum on
the grasp test, or a residual to the planned swing) are in the reinforcement learning guide.
"""

# %%
# The environment
# ---------------
# Importing :mod:`brachiation_mj.suite.gym` registers the Gymnasium ids. ``flat_observation``
# gives one float32 Box of 14 numbers instead of a Dict.
import os

import gymnasium
import matplotlib.pyplot as plt
import numpy as np
import torch

import brachiation_mj.suite.gym  # noqa: F401  (registers the Brachiation/... ids)

FULL = os.environ.get("BRACHIATION_MJ_DOCS_BUDGET", "full") == "full"
STEPS = 40_000 if FULL else 1_024
EPISODES = 10 if FULL else 2
torch.set_num_threads(1)

env = gymnasium.make("Brachiation/SwingGraspRL-v0", flat_observation=True)
print(env.observation_space)
print(env.action_space)

# %%
# Train
# -----
# Four environments stepped in turn (SB3's ``DummyVecEnv``), each seeded. The logger writes
# nowhere.
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import Logger

venv = make_vec_env("Brachiation/SwingGraspRL-v0", n_envs=4, seed=0, env_kwargs={"flat_observation": True})
model = PPO("MlpPolicy", venv, n_steps=256, batch_size=256, seed=0, device="cpu", verbose=0)
model.set_logger(Logger(folder=None, output_formats=[]))
model.learn(total_timesteps=STEPS)
print(f"trained for {model.num_timesteps} steps")

# %%
# Evaluate
# --------
# Episodes on seeds the training never used, with the policy's mean action, in the dm_control
# task itself: its ``outcome`` says how each episode ended (``grasped``, ``time_limit``,
# ``wrong_bar``, ...). The flat observation is the Dict's arrays in the order of their keys.
from brachiation_mj import suite


def flat(observation):
    return np.concatenate([np.asarray(observation[key], dtype=np.float32).ravel() for key in sorted(observation)])


statuses, closest = [], []
for k in range(EPISODES):
    task_env = suite.load("brachiation", "swing_grasp_rl", task_kwargs={"random": 1_000_000 + k})
    time_step, best = task_env.reset(), np.inf
    while not time_step.last():
        action, _ = model.predict(flat(time_step.observation), deterministic=True)
        time_step = task_env.step(action)
        best = min(best, float(np.hypot(*time_step.observation["hand_to_target"])))
    statuses.append(task_env.task.outcome.status)
    closest.append(best)
for k, (s, d) in enumerate(zip(statuses, closest)):
    print(f"episode {k}: {s}, closest approach {100 * d:.1f} cm")

fig, ax = plt.subplots(figsize=(6, 3))
ax.bar(range(EPISODES), [100 * d for d in closest])
ax.set_xlabel("evaluation episode")
ax.set_ylabel("closest approach to the bar (cm)")
fig.tight_layout()

# %%
# The batched environment
# -----------------------
# :func:`brachiation_mj.suite.batched.make` steps many copies of a task together, in one MuJoCo batch,
# with transitions bit-identical to the dm_control task's. It is a Gymnasium ``VectorEnv``
# (``scripts/train_rl.py`` adapts it to Stable-Baselines3's own VecEnv for training).
from brachiation_mj.suite import batched

envs = batched.make("swing_grasp_rl", num_envs=16, seed=0)
obs, info = envs.reset()
rng = np.random.default_rng(0)
for _ in range(20):
    obs, reward, terminated, truncated, info = envs.step(rng.uniform(-1, 1, size=(16, 2)))
print(obs.shape, obs.dtype, reward.shape)
envs.close()
