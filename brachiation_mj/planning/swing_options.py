"""The options of a swing's planning by collocation (:class:`SwingOptions`) and the checks of
its inputs. Outside the collocation package, so that reading a planned swing back from the plan
cache (:mod:`brachiation_mj.planning.plan_cache`) imports no solver.

Every planning entry point of the package (``solve``, ``least_violation``, ``solve_near``,
``solve_by_continuation``, ``solve_sequence``, ``least_effort_swing``, ``line_start``,
``solve_line``, and :mod:`brachiation_mj.planning.plan_cache`'s ``plan`` and ``plan_near``)
takes its options one way: ``f(first, options=None, *, <its own few keywords>, **overrides)``,
where ``options`` is a :class:`SwingOptions` (default: every field's default) and
``overrides`` are field names of it, e.g. ``solve(T="auto", hand=1, spacing=0.26)``
(:func:`swing_options`). An entry point that plans with the L2 effort only refuses any
other ``objective``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from brachiation_mj.checks import Progress, check_int, check_number, report
from brachiation_mj.errors import ParameterError
from brachiation_mj.planning.overrides import with_overrides
from brachiation_mj.robot.params import (
    DT,
    PAPER_MOTOR,
    PAPER_ROBOT,
    SWING_TIME,
    MotorParams,
    RobotParams,
    check_seconds,
    whole_steps,
)

#: Default number of knot points (70 intervals).
DEFAULT_KNOTS: int = 71
#: Fewest knot points accepted.
MIN_KNOTS: int = 20
#: Default docking time (s) of a 0.7 s swing (the phase is dock_time_s / 0.7 of T).
DOCK_TIME_S: float = 0.06
#: Range of swing times (s) searched by ``solve(T="auto")`` and the T-free solves.
T_SEARCH_RANGE: tuple[float, float] = (0.30, 1.40)


@dataclass(frozen=True)
class SwingOptions:
    """What a swing is planned for and how (units in the names' docs; checked where used).

    ``robot``, ``motor``: the physical robot and its motors. ``hand`` 2 (the paper's swing,
    link 1 holds) or 1 (the mirrored robot, link 2 holds); ``spacing`` (m) the distance to
    the rear and front bars (a number or (rear, front); None: the ladder's X0 = 2 l1 sin 25
    deg), ``height`` (m) theirs above the holding bar, ``tilt`` (rad) the body's turn from
    the vertical at (start, end) (:func:`brachiation_mj.planning.gaps.swing_gap`).
    ``dock_time_s`` (s): the docking phase of a 0.7 s swing, scaled with T (0: none).
    ``margin``: fraction of the motor envelope kept free. ``knots``: collocation knot points.
    ``objective``: ``"l2"`` (integral of U2^2 + U3^2) or ``"l1"`` (of ``|U2| + |U3|``).
    ``seed``, ``guesses``: the starting guesses of the multi-start least violation.
    ``T_range`` (s): the swing times a T-free solve searches. ``solver_cache``: how the
    compiled solver is used (:data:`~.problem.CACHE_MODES`; the result does not depend on it).
    """

    robot: RobotParams = PAPER_ROBOT
    motor: MotorParams = PAPER_MOTOR
    hand: int = 2
    spacing: float | tuple[float, float] | None = None
    height: float | tuple[float, float] = 0.0
    tilt: float | tuple[float, float] = 0.0
    dock_time_s: float = DOCK_TIME_S
    margin: float = 0.0
    knots: int = DEFAULT_KNOTS
    objective: str = "l2"
    seed: int = 0
    guesses: int = 4
    T_range: tuple[float, float] = T_SEARCH_RANGE
    solver_cache: str = "auto"

    def replace(self, **changes: Any) -> SwingOptions:
        """A copy with ``changes`` (field names; ParameterError naming any other)."""
        return swing_options(self, changes)

    def gap(self):
        """The :class:`~brachiation_mj.planning.gaps.SwingGap` of ``hand``, ``spacing``,
        ``height`` and ``tilt`` for ``robot`` (ParameterError naming a bad value)."""
        from brachiation_mj.planning.gaps import swing_gap

        return swing_gap(self.hand, self.spacing, self.height, self.robot, self.tilt)


#: The field names of :class:`SwingOptions`.
OPTION_NAMES: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(SwingOptions))


def swing_options(options: SwingOptions | None = None, overrides: dict[str, Any] | None = None) -> SwingOptions:
    """``options`` (default :class:`SwingOptions`()) with the fields of ``overrides`` replaced;
    ParameterError naming any key that is not a field, or an ``options`` of another type
    (:func:`brachiation_mj.planning.overrides.with_overrides`)."""
    return with_overrides(SwingOptions, options, overrides)


def l2_only(options: SwingOptions, what: str) -> SwingOptions:
    """``options`` if its objective is ``"l2"``, else ParameterError naming ``what`` (an entry
    point that plans with the L2 effort only)."""
    if options.objective != "l2":
        raise ParameterError(f"{what} plans with objective 'l2' only, got objective={options.objective!r}")
    return options


def check_swing_time(T, dt: float = DT) -> float:
    """``T`` (s) as a float (rounded to 1e-12 s): any finite T > 0 (ParameterError naming it
    otherwise). A T off the ``dt`` grid is solved as well; its saved trajectory is then sampled
    at the uniform step T / ceil(T / dt) (:func:`.resample.resample`)."""
    value = check_seconds(T)
    n = whole_steps(value, dt)
    if n is not None:
        return round(n * dt, 12)  # on the grid: exactly its whole number of steps
    return round(value, 12)


def check_knots(knots) -> int:
    """The number of knot points as an int >= :data:`MIN_KNOTS`, else ParameterError."""
    return check_int("knots", knots, low=MIN_KNOTS)


def check_dock_time(dock_time_s) -> float:
    """The docking time (s) as a float in [0, 0.35] (at most half of a 0.7 s swing), else
    ParameterError naming the value."""
    return check_number("dock_time_s", dock_time_s, low=0.0, high=0.5 * SWING_TIME)


def progress_notes(progress: Progress | None):
    """A ``note(message)`` that reports stage after stage to ``progress`` (total unknown)."""
    done = 0

    def note(message: str) -> None:
        nonlocal done
        done += 1
        report(progress, done, None, message)

    return note


__all__ = [
    "DEFAULT_KNOTS",
    "DOCK_TIME_S",
    "MIN_KNOTS",
    "OPTION_NAMES",
    "T_SEARCH_RANGE",
    "SwingOptions",
    "check_dock_time",
    "check_knots",
    "check_swing_time",
    "l2_only",
    "progress_notes",
    "swing_options",
]
