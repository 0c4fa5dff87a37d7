"""The scenario flags of the commands that run a robot unlike the planned one (``robustness``,
``ladder``): one factor level per flag (:mod:`brachiation_mj.sim.scenario`), stated once here.

:func:`add_factor_flags` adds them to a parser; :func:`factor_levels` reads the given ones from
parsed arguments; :func:`apply_factor_flags` sets them on a scenario.
"""

from __future__ import annotations

import argparse
import math

#: Parsed-argument name -> the factor (and flag) name of
#: :func:`brachiation_mj.studies.robustness_conditions.with_level`.
FLAGS: dict[str, str] = {
    "mass": "mass",
    "motor": "motor",
    "friction": "friction",
    "start_angle": "start-angle",
    "start_velocity": "start-velocity",
    "encoder": "encoder",
    "delay": "delay",
}


def add_factor_flags(parser: argparse.ArgumentParser, title: str, default_start: bool = False) -> None:
    """Add ``--mass`` .. ``--delay`` (one level each, default unset) to ``parser`` in an
    argument group named ``title``; ``default_start``: the command's default already has the
    realistic start noise (its help says so)."""
    start = "realistic and default" if default_start else "realistic"
    g = parser.add_argument_group(title)
    g.add_argument("--mass", type=float, help="body mass/COM/inertia factor 1 +- L (realistic 0.1)")
    g.add_argument("--motor", type=float, help="dcmotor R and Kt factor 1 +- L (realistic 0.1)")
    g.add_argument("--friction", type=float, help="hook friction mu1 up to L N m s (realistic 0.02)")
    g.add_argument("--start-angle", type=float, help=f"initial angles +- L deg ({start} 1)")
    g.add_argument("--start-velocity", type=float, help=f"initial rates +- L deg/s ({start} 3)")
    g.add_argument("--encoder", type=int, help="counts per revolution, 0 = true state (realistic 2000)")
    g.add_argument("--delay", type=float, help="actuation delay in s (realistic 0.005)")


def factor_levels(args: argparse.Namespace) -> dict[str, float]:
    """``{factor: level}`` of the factor flags given (unset ones left out)."""
    return {factor: getattr(args, attr) for attr, factor in FLAGS.items() if getattr(args, attr) is not None}


def apply_factor_flags(scenario, args: argparse.Namespace):
    """``scenario`` (a :class:`~brachiation_mj.sim.scenario.Scenario`) with the levels of the
    factor flags given. ParameterError names a flag whose level is not a finite number >= 0."""
    from brachiation_mj.errors import ParameterError
    from brachiation_mj.studies.robustness_conditions import with_level

    for factor, value in factor_levels(args).items():
        if not math.isfinite(value) or value < 0:
            raise ParameterError(f"--{factor} must be a finite number >= 0, got {value!r}")
        scenario = with_level(scenario, factor, value)
    return scenario


__all__ = ["FLAGS", "add_factor_flags", "apply_factor_flags", "factor_levels"]
