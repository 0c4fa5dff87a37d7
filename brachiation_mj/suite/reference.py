"""The reference policy: track a planned swing with a controller, and run episodes.

:class:`ReferencePolicy` maps a dm_env TimeStep to an action: it reads the time and the
paper-order angles and velocities from the environment's physics (as dm_control viewers'
policies may hold the physics), asks the controller (``controller="tvlqr"``, the default:
:class:`~brachiation_mj.control.tvlqr.TVLQRController`; ``"pd"``:
:class:`~brachiation_mj.control.tracking.TrackingController`; see
:mod:`brachiation_mj.control.choice`) for the dcmotor voltages and divides them by the supply
voltage. It acts once per control step.
"""

from __future__ import annotations

import dataclasses

import dm_env
import numpy as np

from brachiation_mj.checks import Progress, check_choice, check_int, check_seed, report
from brachiation_mj.control.choice import CONTROLLERS, DEFAULT_CONTROLLER
from brachiation_mj.control.choice import make as make_controller
from brachiation_mj.errors import ParameterError
from brachiation_mj.planning.trajectory import Trajectory
from brachiation_mj.suite.physics import Physics
from brachiation_mj.suite.swing import Outcome


class ReferencePolicy:
    """TimeStep -> action in [-1, 1]^2: ``controller.voltage / supply``."""

    def __init__(
        self, physics: Physics, trajectory: Trajectory, controller: str = DEFAULT_CONTROLLER, **controller_kwargs
    ):
        """``controller``: ``tvlqr`` (default) or ``pd``; ``controller_kwargs`` go to its
        constructor (``motor``; ``kp``, ``kd`` for the PD); the motor defaults to the
        trajectory's."""
        if not isinstance(physics, Physics):
            raise ParameterError(f"physics must be a brachiation_mj.suite Physics, got {type(physics).__name__}")
        if not isinstance(trajectory, Trajectory):
            raise ParameterError(f"trajectory must be a Trajectory, got {type(trajectory).__name__}")
        from brachiation_mj.planning.gaps import check_swing_task_gap

        check_swing_task_gap(trajectory, "the reference policy")
        controller_kwargs.setdefault("motor", trajectory.motor)
        self._supply = float(controller_kwargs["motor"].rated_voltage)
        self._physics = physics
        self.controller_name = check_choice("controller", controller, CONTROLLERS)
        self.controller = make_controller(controller, trajectory, **controller_kwargs)

    def __call__(self, time_step: dm_env.TimeStep) -> np.ndarray:
        if time_step.first():
            self.controller.reset()
        p = self._physics
        volts = self.controller.voltage(float(p.time()), p.angles(), p.velocities())
        return np.clip(np.asarray(volts, dtype=float) / self._supply, -1.0, 1.0)


@dataclasses.dataclass(frozen=True)
class Evaluation:
    """Episodes of the reference policy: outcomes in order, and their summary."""

    task: str
    seed: int
    outcomes: tuple[Outcome, ...]
    controller: str = DEFAULT_CONTROLLER

    @property
    def episodes(self) -> int:
        """The number of episodes evaluated."""
        return len(self.outcomes)

    @property
    def success_rate(self) -> float:
        """The fraction of episodes that grasped (0 for none)."""
        return sum(o.grasped for o in self.outcomes) / max(1, len(self.outcomes))

    @property
    def grasp_times_s(self) -> list[float]:
        """Grasp times (s) of the successful episodes."""
        return [float(o.time_s) for o in self.outcomes if o.grasped and o.time_s is not None]

    @property
    def impact_speeds_mps(self) -> list[float]:
        """hook2_tip's speed (m/s) at the grasp, successful episodes."""
        return [float(o.impact_speed_mps) for o in self.outcomes if o.grasped and o.impact_speed_mps is not None]

    def failures(self) -> dict[str, int]:
        """Number of failed episodes by status."""
        out: dict[str, int] = {}
        for o in self.outcomes:
            if not o.grasped:
                out[o.status] = out.get(o.status, 0) + 1
        return out

    def to_dict(self) -> dict:
        """The evaluation as JSON-ready values: task, controller, seed, episodes, success rate,
        grasp times (s), impact speeds (m/s), the failures and each episode's outcome."""
        return {
            "task": self.task,
            "controller": self.controller,
            "seed": self.seed,
            "episodes": self.episodes,
            "success_rate": self.success_rate,
            "grasp_time_s": self.grasp_times_s,
            "impact_speed_mps": self.impact_speeds_mps,
            "failures": self.failures(),
            "outcomes": [
                {
                    "status": o.status,
                    "time_s": o.time_s,
                    "bar": o.bar,
                    "part": o.part,
                    "impact_speed_mps": o.impact_speed_mps,
                    "tip_distance_m": o.tip_distance_m,
                    "release_time_s": o.release_time_s,
                    "rejected_touches": len(o.rejected_touches),
                    "message": o.message,
                }
                for o in self.outcomes
            ],
        }


def evaluate(
    trajectory: Trajectory,
    episodes: int = 100,
    seed: int = 0,
    task_name: str = "swing_grasp",
    task_kwargs: dict | None = None,
    progress: Progress | None = None,
    controller: str = DEFAULT_CONTROLLER,
    **controller_kwargs,
) -> Evaluation:
    """Run ``episodes`` episodes of one environment seeded with ``seed`` (episode k is the
    k-th reset of that environment) with the reference policy (``controller``: tvlqr or pd);
    after each,
    ``progress(done, episodes, status)`` (the episode's outcome status)."""
    from brachiation_mj import suite

    episodes = check_int("episodes", episodes, low=1)
    seed = check_seed("seed", seed)
    kwargs = dict(task_kwargs or {})
    kwargs["random"] = seed
    env = suite.load("brachiation", task_name, task_kwargs=kwargs)
    policy = ReferencePolicy(env.physics, trajectory, controller, **controller_kwargs)
    outcomes = []
    for k in range(episodes):
        time_step = env.reset()
        while not time_step.last():
            time_step = env.step(policy(time_step))
        outcomes.append(env.task.outcome)
        report(progress, k + 1, episodes, env.task.outcome.status)
    return Evaluation(task=task_name, seed=seed, outcomes=tuple(outcomes), controller=controller)
