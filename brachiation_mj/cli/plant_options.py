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
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from brachiation_mj.sysid.plant import Plant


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
    from brachiation_mj.sysid.params_file import load_params
    from brachiation_mj.sysid.plant import PAPER_PLANT

    path = getattr(args, "params_file", None)
    return PAPER_PLANT if path is None else load_params(path)


def resolve_plant(args: argparse.Namespace) -> Plant:
    """The plant of ``--plant``, else of ``--params``, else the paper's."""
    from brachiation_mj.sysid.params_file import load_params

    path = getattr(args, "plant_file", None)
    if path is None:
        return resolve_params(args)
    return load_params(path)


def planner_overrides(params: Plant) -> dict:
    """The planners' ``robot`` and ``motor`` options for ``params`` (the envelope both motors
    deliver, :attr:`Plant.motor <brachiation_mj.sysid.plant.Plant.motor>`); none for the
    paper's robot, whose plans are then made exactly as without the option."""
    from brachiation_mj.sysid.plant import PAPER_PLANT

    if params.robot == PAPER_PLANT.robot and params.motor == PAPER_PLANT.motor:
        return {}
    return {"robot": params.robot, "motor": params.motor}


def simulated_plant(plant: Plant) -> Plant | None:
    """``plant`` for a task's ``params`` or a study's ``plant``; None for the paper's robot
    without delay (the task's default model, unchanged)."""
    from brachiation_mj.sysid.plant import PAPER_PLANT

    return None if plant == PAPER_PLANT else plant


def check_trajectory_robot(trajectory, params: Plant, option: str = "--params") -> None:
    """ParameterError unless ``trajectory`` was planned for ``params``'s robot and motor (the
    controller assumes the robot its plan was made for)."""
    from brachiation_mj.errors import ParameterError

    if trajectory.robot != params.robot or trajectory.motor != params.motor:
        raise ParameterError(
            f"the trajectory was planned for another robot or motor than {option}'s; plan it for "
            f"that robot (brachiation-mj find {option} PARAMS.toml) or leave {option} out"
        )


__all__ = [
    "add_plant_options",
    "check_trajectory_robot",
    "planner_overrides",
    "resolve_params",
    "resolve_plant",
    "simulated_plant",
]
