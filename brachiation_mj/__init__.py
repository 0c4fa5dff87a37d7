"""brachiation_mj: the three-link brachiation robot of the 1994 paper, in MuJoCo.

Data flows one way: ``params`` -> ``analytic`` and ``model`` (MJCF) -> trajectories ->
controllers -> tasks -> rendering -> ``cli``.
"""

from brachiation_mj.params import (
    DT,
    FINAL_POSTURE,
    INITIAL_POSTURE,
    PAPER_MOTOR,
    PAPER_ROBOT,
    SWING_TIME,
    MotorParams,
    RobotParams,
    bar_spacing,
)

__version__ = "0.1.0"

__all__ = [
    "DT",
    "FINAL_POSTURE",
    "INITIAL_POSTURE",
    "PAPER_MOTOR",
    "PAPER_ROBOT",
    "SWING_TIME",
    "MotorParams",
    "RobotParams",
    "bar_spacing",
]
