"""The ``--params`` and ``--plant`` options: parameter files for any command.

``--params PARAMS.toml`` is the robot the planner and the controller assume; ``--plant
PARAMS.toml`` the robot that is simulated (a plan made for one robot run on another). Both
default to the paper's robot (Tables 2 and 3, no delay); ``--plant`` defaults to ``--params``'s
file when only that is given. Files are read when the arguments are resolved, before any
simulation, so a malformed file is refused first (naming its key).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from brachiation_mj.sysid.params_file import load_params
from brachiation_mj.sysid.plant import PAPER_PLANT, Plant


def add_plant_options(parser: argparse.ArgumentParser, params: bool = True, plant: bool = True) -> None:
    """Add ``--params`` (if ``params``) and ``--plant`` (if ``plant``) to ``parser``."""
    if params:
        parser.add_argument(
            "--params",
            dest="params_file",
            type=Path,
            default=None,
            metavar="PARAMS.toml",
            help="parameter file of the robot the planner and controller assume (default: the paper's)",
        )
    if plant:
        parser.add_argument(
            "--plant",
            dest="plant_file",
            type=Path,
            default=None,
            metavar="PARAMS.toml",
            help="parameter file of the robot that is simulated (default: --params, else the paper's)",
        )


def resolve_params(args: argparse.Namespace) -> Plant:
    """The plant of ``--params`` (the paper's without it)."""
    path = getattr(args, "params_file", None)
    return PAPER_PLANT if path is None else load_params(path)


def resolve_plant(args: argparse.Namespace) -> Plant:
    """The plant of ``--plant``, else of ``--params``, else the paper's."""
    path = getattr(args, "plant_file", None)
    if path is None:
        return resolve_params(args)
    return load_params(path)


__all__ = ["add_plant_options", "resolve_params", "resolve_plant"]
