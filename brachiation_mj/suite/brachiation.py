"""The brachiation domain, as a dm_control suite domain module: its ``SUITE`` of tasks,
``get_model_and_assets`` and ``Physics``.

The physics is :mod:`brachiation_mj.suite.physics`; the tasks are in
:mod:`brachiation_mj.suite.swing` (``swing_grasp``, ``swing_grasp_exact``) and
:mod:`brachiation_mj.suite.ladder_task` (``ladder``, ``ladder_irregular``).
"""

from __future__ import annotations

from brachiation_mj.suite import ladder_task as _ladder_task  # noqa: F401 (registers the ladder tasks in SUITE)
from brachiation_mj.suite.physics import BarContact, Physics
from brachiation_mj.suite.swing import (
    ANGLE_NOISE,
    CAPTURE_RADIUS,
    DIVERGED,
    GRASPED,
    MAX_GRASP_SPEED,
    OTHER_PART,
    RUNNING,
    SUITE,
    TIME_LIMIT,
    TOUCH_TOLERANCE,
    VELOCITY_NOISE,
    WRONG_BAR,
    Outcome,
    RejectedTouch,
    SwingGrasp,
    get_model_and_assets,
    swing_grasp,
    swing_grasp_exact,
)
from brachiation_mj.suite.swing_rl import swing_grasp_rl  # registers swing_grasp_rl in SUITE

__all__ = [
    "ANGLE_NOISE",
    "CAPTURE_RADIUS",
    "DIVERGED",
    "GRASPED",
    "MAX_GRASP_SPEED",
    "OTHER_PART",
    "RUNNING",
    "SUITE",
    "TIME_LIMIT",
    "TOUCH_TOLERANCE",
    "VELOCITY_NOISE",
    "WRONG_BAR",
    "BarContact",
    "Outcome",
    "Physics",
    "RejectedTouch",
    "SwingGrasp",
    "get_model_and_assets",
    "swing_grasp",
    "swing_grasp_exact",
    "swing_grasp_rl",
]
