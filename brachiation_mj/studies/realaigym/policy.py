"""A trained swing policy as a protocol controller: a Stable-Baselines3 run directory scored
like the model-based controllers.

:class:`PolicyController` loads a run directory (:func:`brachiation_mj.rl.runs.load_run`; the
RL extra is imported only here, when a policy is scored) and acts through the same
``voltage(t, q, qd)`` as the controllers, so :class:`~.episode.PerturbedPolicy` hands it the
perturbed state (delayed, with velocity noise) and perturbs its commands as theirs. From that
state it builds the observation the swing task gives
(:meth:`brachiation_mj.suite.swing.SwingGrasp.get_observation`, flattened in the order of
:data:`brachiation_mj.rl.envs.OBSERVATION_LAYOUT`): sin/cos of the angles, the rates, hook2_tip
-> bar_target and hook2_tip's velocity through the kinematics (eqs. 2-1 .. 2-8) of the read
angles, and the time remaining of the episode's time limit. It asks the policy for its
deterministic action once per control step of the run's task (:attr:`control_timestep_s`:
10 ms for ``swing_grasp_rl``) and holds it in between, as the task does; a residual run's
action is added to the planned swing's feed-forward (:func:`brachiation_mj.rl.residual.applied_actions`).

Only swing runs whose policy takes the swing task's observation can be scored: a ladder run or
a policy of another observation shape is a ParameterError naming the run directory and both
shapes.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from brachiation_mj.errors import ParameterError
from brachiation_mj.robot import kinematics
from brachiation_mj.robot.params import DT, PAPER_MOTOR, bar_spacing

#: The protocol's label of a scored policy (beside the controllers' names).
POLICY: str = "policy"

if TYPE_CHECKING:
    from brachiation_mj.rl.runs import Run

_RUNS: dict[str, Run] = {}


def swing_observation(t: float, q, qd, time_limit: float) -> np.ndarray:
    """The swing task's flat observation (14,) of the read state (q, qd) at ``t`` (s) in an
    episode of ``time_limit`` s (module docstring)."""
    q = np.asarray(q, dtype=float)
    qd = np.asarray(qd, dtype=float)
    target = np.array([bar_spacing(), 0.0])
    return np.concatenate(
        [
            np.sin(q),
            np.cos(q),
            qd,
            target - kinematics.hook2(q),
            kinematics.hook2_velocity_xz(q, qd),
            [time_limit - t],
        ]
    ).astype(np.float32)


def load(run_dir) -> Run:
    """The :class:`brachiation_mj.rl.runs.Run` of ``run_dir``, loaded once per process and
    checked to take the swing task's observation."""
    from brachiation_mj.rl.envs import OBSERVATION_SIZE
    from brachiation_mj.rl.runs import load_run

    key = str(Path(run_dir).resolve())
    if key not in _RUNS:
        run = load_run(run_dir)
        shape = tuple(run.model.observation_space.shape)
        if run.kind != "swing" or shape != (OBSERVATION_SIZE,):
            raise ParameterError(
                f"run directory {str(run_dir)!r}: a {run.kind} policy of observations {shape}; the protocol "
                f"scores swing policies of the swing task's observation ({OBSERVATION_SIZE},)"
            )
        _RUNS[key] = run
    return _RUNS[key]


def check_run(run_dir) -> str:
    """``run_dir`` as a string if it holds a run directory's config and policy file
    (:func:`brachiation_mj.rl.runs.read_config`; no import of the RL extra), else ParameterError."""
    from brachiation_mj.rl.runs import read_config

    read_config(run_dir)
    return str(run_dir)


class PolicyController:
    """The policy of the run in ``run_dir`` as ``voltage(t, q, qd)`` in an episode of
    ``time_limit`` s (module docstring)."""

    def __init__(self, run_dir, time_limit: float) -> None:
        from brachiation_mj.rl.residual import FeedForward

        self.run = load(run_dir)
        self.time_limit = float(time_limit)
        self.motor = PAPER_MOTOR
        self.control_timestep_s = float(self.run.task_kwargs.get("control_timestep", 0.0)) or _task_timestep(
            self.run.task
        )
        ff = self.run.feed_forward
        self._feed_forward = None if ff is None else FeedForward(ff.trajectory, self.time_limit)
        self.reset()

    def reset(self) -> None:
        """Start a new episode: the policy is asked again at the first control step."""
        self._next = 0.0
        self._action = np.zeros(2)

    def action(self, t: float, q, qd) -> np.ndarray:
        """The supply fractions (U2, U3) the policy sends for the read state at ``t``."""
        from brachiation_mj.rl.residual import applied_actions

        obs = swing_observation(t, q, qd, self.time_limit)[None]
        a, _ = self.run.model.predict(self.run.normalize(obs), deterministic=True)
        return np.clip(applied_actions(a, obs, self._feed_forward)[0], -1.0, 1.0)

    def voltage(self, t: float, q, qd) -> np.ndarray:
        """Armature voltages (V): the held action times the supply, a new one each control step."""
        if t >= self._next - 0.5 * DT:
            self._action = self.action(t, q, qd)
            self._next = t + self.control_timestep_s
        return self._action * self.motor.rated_voltage


def _task_timestep(task: str) -> float:
    """The control step (s) of the swing task ``task`` (``swing_grasp_rl``: 10 ms; else DT)."""
    if task == "swing_grasp_rl":
        from brachiation_mj.suite.swing_rl import CONTROL_TIMESTEP

        return CONTROL_TIMESTEP
    return DT


__all__ = ["POLICY", "PolicyController", "check_run", "load", "swing_observation"]
