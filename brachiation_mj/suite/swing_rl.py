"""swing_grasp_rl: swing_grasp made learnable by a policy-gradient agent.

Same robot, start, hand rule, grasp test (hook2 touching bar_target within ``capture_radius``
of its axis, slower than ``max_grasp_speed``), failures and time limit as
:mod:`brachiation_mj.suite.swing` (the class :class:`SwingGraspRL` subclasses
:class:`~brachiation_mj.suite.swing.SwingGrasp`); three things differ, each for a reason
measured on swing_grasp (README, "Training a controller"):

* **Control step** :data:`CONTROL_TIMESTEP` = 10 ms (5 physics steps of 2 ms per action,
  the action held): 150 decisions per 1.5 s episode instead of 750, so the 0.65 s swing is
  65 decisions, within a discount horizon of 1 / (1 - 0.99). The grasp, the failures and the
  release are still detected after *every* physics step (:class:`SubstepPhysics`), as in
  swing_grasp: a hand cannot pass through the grasp between two decisions.
* **Grasp reward** ``1 + (time remaining) / CONTROL_TIMESTEP``: at least what hovering at the
  bar could still earn (at most 1 per step). In swing_grasp the grasp pays 1 and ends the
  episode while every step near the bar pays about 1, so an agent that keeps its hand beside
  the bar earns more than one that grasps.
* **Shaped reward** per step ``0.5 * far + 0.5 * near * slow``: ``far`` is swing_grasp's
  Gaussian of the distance (0.1 at twice the bar spacing), ``near`` a Gaussian of the distance
  that is 0.1 at :data:`NEAR_MARGIN` (5 cm), and ``slow`` is 1 at speeds up to
  ``max_grasp_speed`` and falls as a Gaussian to 0.1 at ``max_grasp_speed + SPEED_MARGIN``:
  the hand is rewarded for arriving slowly, which the grasp test requires.

``randomize`` (a scenario name or Scenario, as swing_grasp's) draws the scenario per episode;
the encoders' velocity differences and the delay FIFO count in 10 ms control steps.

The original swing_grasp is unchanged.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from dm_control.rl import control

from brachiation_mj.checks import check_environment_kwargs
from brachiation_mj.mjcf.hands import CAPTURE_RADIUS, MAX_GRASP_SPEED
from brachiation_mj.robot.params import DT
from brachiation_mj.suite.physics import Physics
from brachiation_mj.suite.reward import gaussian
from brachiation_mj.suite.swing import (
    ANGLE_NOISE,
    DEFAULT_TIME_LIMIT,
    GRASPED,
    SUITE,
    VELOCITY_NOISE,
    SwingGrasp,
    SwingTaskOptions,
    get_model_and_assets,
)

#: Physics steps per action.
SUB_STEPS: int = 5
#: Control step (s): 5 physics steps of DT = 2 ms.
CONTROL_TIMESTEP: float = SUB_STEPS * DT
#: Distance (m) of hook2_tip from bar_target's axis at which the ``near`` term is 0.1.
NEAR_MARGIN: float = 0.05
#: Speed (m/s) beyond max_grasp_speed at which the ``slow`` term is 0.1.
SPEED_MARGIN: float = 1.0


def shaped_reward(
    distance_m,
    speed_mps,
    grasped,
    time_remaining_s,
    *,
    reward_margin_m: float,
    max_grasp_speed_mps: float = MAX_GRASP_SPEED,
):
    """The step reward of swing_grasp_rl (module docstring), elementwise over arrays.

    ``distance_m``: hook2_tip to bar_target's axis; ``speed_mps``: hook2_tip's speed;
    ``grasped``: the episode's outcome is a grasp (this step); ``time_remaining_s``: the
    time limit minus the time; ``reward_margin_m``: the distance at which ``far`` is 0.1.
    """
    distance = np.asarray(distance_m, dtype=float)
    far = gaussian(distance, reward_margin_m)
    near = gaussian(distance, NEAR_MARGIN)
    excess = np.maximum(np.asarray(speed_mps, dtype=float) - max_grasp_speed_mps, 0.0)
    slow = gaussian(excess, SPEED_MARGIN)
    bonus = 1.0 + np.maximum(np.asarray(time_remaining_s, dtype=float), 0.0) / CONTROL_TIMESTEP
    return np.where(grasped, bonus, 0.5 * far + 0.5 * near * slow)


class SubstepPhysics(Physics):
    """The suite's Physics whose ``step(n)`` takes n single steps and calls
    :attr:`after_substep` (if set) after each, so a task sees every physics step."""

    after_substep: Callable[[Physics], None] | None = None

    def step(self, nstep: int = 1) -> None:
        """``nstep`` single physics steps, :attr:`after_substep` called after each."""
        for _ in range(nstep):
            super().step(1)
            if self.after_substep is not None:
                self.after_substep(self)


class SwingGraspRL(SwingGrasp):
    """swing_grasp with the detection after every physics step and the shaped reward."""

    def initialize_episode(self, physics: Physics) -> None:
        """Start the episode as the swing task does; with a sub-stepping physics, the grasp
        detection runs after every physics sub-step."""
        super().initialize_episode(physics)
        if isinstance(physics, SubstepPhysics):
            physics.after_substep = self.detect

    def after_step(self, physics: Physics) -> None:
        """The swing task's detection after the control step when the physics takes one step per
        action (else it ran at each sub-step); the reward colours either way."""
        if not isinstance(physics, SubstepPhysics):  # one physics step per action
            super().after_step(physics)
        else:
            self.show_reward(physics)

    def get_reward(self, physics: Physics) -> float:
        """:func:`shaped_reward` of the current state."""
        return float(
            shaped_reward(
                physics.hand_distance_to_target(),
                physics.hand_speed(),
                self.status == GRASPED,
                self.time_limit - physics.time(),
                reward_margin_m=self.reward_margin,
                max_grasp_speed_mps=self.max_grasp_speed,
            )
        )


@SUITE.add()
def swing_grasp_rl(
    time_limit: float = DEFAULT_TIME_LIMIT,
    random=None,
    environment_kwargs=None,
    angle_noise: float = ANGLE_NOISE,
    velocity_noise: float = VELOCITY_NOISE,
    capture_radius: float = CAPTURE_RADIUS,
    max_grasp_speed: float = MAX_GRASP_SPEED,
    randomize=None,
) -> control.Environment:
    """swing_grasp with a 10 ms control step and the shaped reward (module docstring);
    ``randomize``: a scenario (name or Scenario) drawn per episode, as swing_grasp's: the
    encoders' differences and the delay FIFO count in control steps of 10 ms."""
    options = SwingTaskOptions(
        capture_radius=capture_radius,
        max_grasp_speed=max_grasp_speed,
        randomize=randomize,
        angle_noise=angle_noise,
        velocity_noise=velocity_noise,
    )
    task = SwingGraspRL(options, time_limit=time_limit, random=random)
    kwargs = check_environment_kwargs(environment_kwargs)
    if "n_sub_steps" not in kwargs:
        kwargs.setdefault("control_timestep", CONTROL_TIMESTEP)
    physics = SubstepPhysics.from_xml_string(*get_model_and_assets())
    env = control.Environment(physics, task, time_limit=time_limit, **kwargs)
    task.set_control_timestep(env.control_timestep())
    return env


__all__ = [
    "CONTROL_TIMESTEP",
    "NEAR_MARGIN",
    "SPEED_MARGIN",
    "SUB_STEPS",
    "SubstepPhysics",
    "SwingGraspRL",
    "shaped_reward",
    "swing_grasp_rl",
]
