"""The swing problem of a set of swing options: the collocation problem a solve solves, and
the options its solves read (:func:`swing_problem`), built in this one place from
:class:`~brachiation_mj.planning.swing_options.SwingOptions`."""

from __future__ import annotations

from typing import Any, NamedTuple

from brachiation_mj.checks import check_choice, check_int, check_seed, check_T_range
from brachiation_mj.planning.collocation.problem import OBJECTIVES, CollocationProblem, problem
from brachiation_mj.planning.swing_options import SwingOptions, check_dock_time, check_knots, swing_options
from brachiation_mj.robot.motor import check_margin


class SwingProblem(NamedTuple):
    """A swing's problem and the options its solves read (:func:`swing_problem`)."""

    #: the built problem
    prob: CollocationProblem
    #: fraction of the envelope kept free
    margin: float
    #: seed of the starting guesses
    seed: int
    #: number of starting guesses
    guesses: int
    #: swing times (s) a T-free solve searches
    T_range: tuple[float, float]


def swing_problem(options: SwingOptions | None = None, **overrides: Any) -> SwingProblem:
    """The problem :func:`solve` solves for ``options`` and ``overrides`` (checked, each bad
    value refused naming it), with the options its solves read."""
    opts = swing_options(options, overrides)
    margin = check_margin(opts.margin)
    knots = check_knots(opts.knots)
    objective = check_choice("objective", opts.objective, OBJECTIVES)
    seed = check_seed("seed", opts.seed)
    guesses = check_int("guesses", opts.guesses, low=1)
    dock_time_s = check_dock_time(opts.dock_time_s)
    gap = opts.gap()
    robot = gap.planning_robot(opts.robot)
    prob = problem(robot, opts.motor, knots, objective, True, opts.solver_cache, gap, dock_time_s)
    return SwingProblem(prob, margin, seed, guesses, check_T_range(opts.T_range))


__all__ = ["SwingProblem", "swing_problem"]
