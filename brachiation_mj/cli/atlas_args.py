"""The robot options of the atlas commands (``sweep``, ``spacings``): the gear ratios, payloads,
docking time and envelope margin of a grid's points, stated once here.

:func:`add_robot_grid_options` adds them to a parser; :func:`robot_grid_options` reads them from
parsed arguments as the keywords of :func:`brachiation_mj.studies.atlas.make_grid`.
"""

from __future__ import annotations

import argparse
from typing import Any

from brachiation_mj.planning.swing_options import DOCK_TIME_S
from brachiation_mj.robot.params import PAPER_MOTOR


def add_robot_grid_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--gear``, ``--payload`` (ranges), ``--dock-time`` and ``--margin`` to ``parser``."""
    parser.add_argument(
        "--gear", default=str(PAPER_MOTOR.gear_ratio), help=f"gear ratios (default {PAPER_MOTOR.gear_ratio})"
    )
    parser.add_argument("--payload", default="0", help="point masses at the body's tip in kg (default 0)")
    parser.add_argument(
        "--dock-time",
        type=float,
        default=DOCK_TIME_S,
        dest="dock_time",
        help=f"docking phase at the end of each swing in s, 0 for none (default {DOCK_TIME_S:g})",
    )
    parser.add_argument("--margin", type=float, default=0.0, help="fraction of the envelope kept free (default 0)")


def robot_grid_options(args: argparse.Namespace) -> dict[str, Any]:
    """The options :func:`add_robot_grid_options` added, parsed: ``gear`` and ``payload`` (tuples,
    :func:`~brachiation_mj.studies.atlas_store.parse_range`), ``dock_time_s`` and ``margin``."""
    from brachiation_mj.studies.atlas_store import parse_range

    return {
        "gear": parse_range("gear", args.gear),
        "payload": parse_range("payload", args.payload),
        "dock_time_s": args.dock_time,
        "margin": args.margin,
    }


__all__ = ["add_robot_grid_options", "robot_grid_options"]
