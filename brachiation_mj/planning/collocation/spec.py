"""What shapes a transcribed swing problem (:class:`ProblemSpec`): the inputs of one NLP.

A :class:`~.problem.CollocationProblem` is built from a spec; the solver cache (:mod:`.cache`)
names its entries by a hash of the spec (with the problem's full IPOPT options), and the
background compile (:mod:`.compile_worker`) rebuilds the problem from a pickled spec.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from brachiation_mj.errors import ParameterError
from brachiation_mj.planning.gaps import SwingGap
from brachiation_mj.planning.swing_options import DEFAULT_KNOTS, DOCK_TIME_S
from brachiation_mj.robot.params import PAPER_MOTOR, PAPER_ROBOT, MotorParams, RobotParams


@dataclass(frozen=True)
class ProblemSpec:
    """The inputs of one transcribed problem. ``robot`` is the planning robot (link 1 holds:
    ``robot.mirrored()`` for a swing of hand 1, as ``gap`` says; None: hand 2 at the ladder's
    default gap), ``knots`` the knot points, ``objective`` ``"l2"`` or ``"l1"``,
    ``with_clearance`` whether the capsule-bar rows are in, ``dock_time_s`` (s) the docking
    phase of a 0.7 s swing, ``ipopt_options`` IPOPT options added to the problem's defaults
    (a mapping; kept as sorted (name, value) pairs so that a spec is hashable)."""

    robot: RobotParams = PAPER_ROBOT
    motor: MotorParams = PAPER_MOTOR
    knots: int = DEFAULT_KNOTS
    objective: str = "l2"
    with_clearance: bool = True
    gap: SwingGap | None = None
    dock_time_s: float = DOCK_TIME_S
    ipopt_options: Any = ()

    def __post_init__(self) -> None:
        opts = self.ipopt_options
        items = opts.items() if isinstance(opts, dict) else opts
        try:
            pairs = tuple(sorted((str(k), v) for k, v in items))
        except (TypeError, ValueError) as exc:
            raise ParameterError(f"ipopt_options must be a mapping of option names, got {opts!r}") from exc
        object.__setattr__(self, "ipopt_options", pairs)

    def ipopt_dict(self) -> dict[str, Any]:
        """``ipopt_options`` as a dict."""
        return dict(self.ipopt_options)

    def replace(self, **changes: Any) -> ProblemSpec:
        """A copy with ``changes`` (field names)."""
        return dataclasses.replace(self, **changes)


__all__ = ["ProblemSpec"]
