"""The controllers by name: ``pd`` (feed-forward + PD on the shoulders) and ``tvlqr``
(time-varying LQR on the full state), and the default.

TVLQR is the default: under the ``realistic`` scenario it grasps where the PD misses
(``brachiation-mj robustness``; figures in the README, "Surviving a real robot").
Its gains depend on the plan only; :func:`make` keeps the linearization of each plan (keyed
by the plan's content, so a plan unpickled in a worker process finds it too) for the life of
the process: computing it per episode would be waste.
"""

from __future__ import annotations

import hashlib

import numpy as np

from brachiation_mj.checks import check_choice
from brachiation_mj.errors import ParameterError
from brachiation_mj.planning.trajectory import Trajectory
from brachiation_mj.robot.params import MotorParams

#: Controller names, in the order the studies report them.
CONTROLLERS: tuple[str, ...] = ("pd", "tvlqr")
#: The default controller (proven under the realistic scenario).
DEFAULT_CONTROLLER: str = "tvlqr"

_LINEARIZATIONS: dict[str, tuple[np.ndarray, np.ndarray]] = {}


def plan_key(trajectory: Trajectory) -> str:
    """A digest of everything the linearization depends on (samples, robot, motor)."""
    h = hashlib.sha256()
    for a in (trajectory.t, trajectory.q, trajectory.qd, trajectory.u):
        h.update(np.ascontiguousarray(a, dtype=float).tobytes())
    h.update(repr(trajectory.robot).encode())
    h.update(repr(trajectory.motor).encode())
    return h.hexdigest()


def linearization(trajectory: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """:func:`brachiation_mj.control.tvlqr.linearize` of ``trajectory``, computed once per process."""
    from brachiation_mj.control import tvlqr

    key = plan_key(trajectory)
    if key not in _LINEARIZATIONS:
        _LINEARIZATIONS[key] = tvlqr.linearize(trajectory)
    return _LINEARIZATIONS[key]


def make(name: str, trajectory: Trajectory, motor: MotorParams | None = None, **kwargs):
    """A controller ``name`` (``pd`` or ``tvlqr``) on ``trajectory``; the motor defaults to the
    trajectory's; ``kwargs`` go to the controller's constructor (``kp``, ``kd`` for the PD;
    the weights for TVLQR)."""
    check_choice("controller", name, CONTROLLERS)
    if not isinstance(trajectory, Trajectory):
        raise ParameterError(f"trajectory must be a Trajectory, got {type(trajectory).__name__}")
    motor = trajectory.motor if motor is None else motor
    if name == "pd":
        from brachiation_mj.control.tracking import TrackingController

        return TrackingController(trajectory, motor=motor, **kwargs)
    from brachiation_mj.control.tvlqr import TVLQRController

    kwargs.setdefault("linearization", linearization(trajectory))
    return TVLQRController(trajectory, motor=motor, **kwargs)


__all__ = ["CONTROLLERS", "DEFAULT_CONTROLLER", "linearization", "make", "plan_key"]
