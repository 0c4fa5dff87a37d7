"""brachiation_mj: the three-link brachiation robot of the 1994 paper, in MuJoCo.

Data flows one way: ``robot`` (parameters, eq. 2-9, kinematics, the motor) -> ``mjcf`` (the
MuJoCo models, the ladder) -> ``planning`` (swings) -> ``control`` (controllers) -> ``sim``
(hands, the ladder's traversal and the gait, scenarios) -> ``suite`` and ``vector`` (tasks) ->
``studies`` -> ``render`` -> ``cli``.
"""

# Import mujoco and dm_control with OpenGL disabled before anything else imports them: no GL
# library is loaded until the first render, which then honours MUJOCO_GL (default egl).
from brachiation_mj import gl_backend  # noqa: F401  (isort: skip)
from brachiation_mj.robot.params import (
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
