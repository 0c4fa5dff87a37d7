"""The hand's position Jacobian: d hook2 (x, z) / d theta, by central differences of
:func:`brachiation_mj.robot.kinematics.hook2` (eqs. 2-1 .. 2-8). The task's hand-velocity
observation and the TVLQR's terminal cost both read it."""

from __future__ import annotations

import numpy as np

from brachiation_mj.robot.kinematics import hook2
from brachiation_mj.robot.params import PAPER_ROBOT, RobotParams


def hook2_jacobian(q, params: RobotParams = PAPER_ROBOT, eps: float = 1e-7) -> np.ndarray:
    """d hook2 (x, z) / d theta at one posture ``q`` (3,), shape (2, 3): central differences of
    :func:`~brachiation_mj.robot.kinematics.hook2` with the step ``eps`` (rad);
    ``hook2_jacobian(q) @ qd`` is the hand's velocity."""
    cols = []
    for i in range(3):
        d = np.zeros(3)
        d[i] = eps
        cols.append((hook2(q + d, params) - hook2(q - d, params)) / (2 * eps))
    return np.stack(cols, axis=-1)


__all__ = ["hook2_jacobian"]
