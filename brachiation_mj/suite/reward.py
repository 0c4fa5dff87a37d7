"""The tasks' dense reward: a Gaussian of a hand's distance to its bar.

1 at the bar's axis and :data:`VALUE_AT_MARGIN` (0.1) at :func:`reward_margin`, twice the bar
spacing (about where the hand starts): dm_control's ``rewards.tolerance(distance, bounds=(0,
0), margin=margin, sigmoid="gaussian", value_at_margin=0.1)``, computed with the same numpy
scalar operations as ``rewards._sigmoids`` (hence the same values, NaN propagating as there).
``swing_grasp`` pays it at every step before the grasp, the ladder tasks weight it as their
shaping term, and ``swing_grasp_rl`` takes it as its ``far`` term (:func:`gaussian`,
elementwise).
"""

from __future__ import annotations

import numpy as np

from brachiation_mj.robot.params import PAPER_ROBOT, RobotParams, bar_spacing

#: The reward at the margin (dm_control's ``value_at_margin``).
VALUE_AT_MARGIN: float = 0.1
#: The scale of dm_control's gaussian sigmoid for :data:`VALUE_AT_MARGIN`, computed as
#: ``rewards._sigmoids`` does.
GAUSSIAN_SCALE = np.sqrt(-2 * np.log(VALUE_AT_MARGIN))
#: The margin in bar spacings.
MARGIN_SPACINGS: float = 2.0


def reward_margin(robot: RobotParams = PAPER_ROBOT) -> float:
    """The Gaussian's margin (m) for ``robot``: :data:`MARGIN_SPACINGS` times its bar spacing."""
    return MARGIN_SPACINGS * bar_spacing(robot)


def gaussian_reward(distance: float, margin: float) -> float:
    """The reward at ``distance`` (m, >= 0) from the bar with the margin ``margin`` (m)."""
    if distance == 0.0:
        return 1.0
    x = np.float64(distance / margin) * GAUSSIAN_SCALE
    return float(np.exp(-0.5 * x**2))


def gaussian(x, margin: float):
    """The same Gaussian elementwise over an array of distances ``x`` (1 at 0, 0.1 at ``margin``)."""
    scaled = np.asarray(x, dtype=float) / margin * GAUSSIAN_SCALE
    return np.exp(-0.5 * scaled * scaled)


__all__ = ["GAUSSIAN_SCALE", "MARGIN_SPACINGS", "VALUE_AT_MARGIN", "gaussian", "gaussian_reward", "reward_margin"]
