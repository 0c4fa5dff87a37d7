"""Reinforcement learning on the brachiation tasks (optional extra ``rl``: Stable-Baselines3).

Nothing else in brachiation_mj imports this package; its modules import Stable-Baselines3.

- :mod:`~brachiation_mj.rl.envs`: the environments a policy runs on (the batched env, or
  :class:`~brachiation_mj.rl.envs.SuiteVectorEnv` for ``randomize``) and the observation's columns;
- :mod:`~brachiation_mj.rl.residual`: the planned swing's feed-forward and residual actions;
- :mod:`~brachiation_mj.rl.sb3_env`: the batched env with Stable-Baselines3's VecEnv API;
- :mod:`~brachiation_mj.rl.shaping`: potential-based reward shaping;
- :mod:`~brachiation_mj.rl.curriculum`: the curriculum on the grasp test;
- :mod:`~brachiation_mj.rl.callbacks`: the learning curve's logger;
- :mod:`~brachiation_mj.rl.curves`: curve.csv / curve.png and the plot of several runs;
- :mod:`~brachiation_mj.rl.evaluation`: a policy's and the planned swing's evaluation episodes;
- :mod:`~brachiation_mj.rl.config`: the hyperparameters and a training run's options;
- :mod:`~brachiation_mj.rl.runs`: run directories (what a run writes, loading a policy again);
- :mod:`~brachiation_mj.rl.training`: PPO on swing_grasp(_rl);
- :mod:`~brachiation_mj.rl.ladder_env` and :mod:`~brachiation_mj.rl.ladder_training`:
  residual PPO on the ladder's first swings.
"""
