"""The atlas commands' robot options: parsed into make_grid's keywords, the paper's by default."""

from __future__ import annotations

import argparse

import pytest

from brachiation_mj.cli.atlas_args import add_robot_grid_options, robot_grid_options
from brachiation_mj.errors import ParameterError
from brachiation_mj.planning.swing_options import DOCK_TIME_S
from brachiation_mj.robot.params import PAPER_MOTOR


def _parsed(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    add_robot_grid_options(parser)
    return parser.parse_args(list(argv))


def test_defaults_are_the_papers_gear_no_payload_the_docking_time_and_no_margin():
    assert robot_grid_options(_parsed()) == {
        "gear": (PAPER_MOTOR.gear_ratio,),
        "payload": (0.0,),
        "dock_time_s": DOCK_TIME_S,
        "margin": 0.0,
    }


def test_ranges_and_numbers_are_parsed():
    args = _parsed("--gear", "30,40", "--payload", "0:0.2:0.1", "--dock-time", "0", "--margin", "0.1")
    got = robot_grid_options(args)
    assert got["gear"] == (30.0, 40.0) and got["payload"] == pytest.approx((0.0, 0.1, 0.2))
    assert (got["dock_time_s"], got["margin"]) == (0.0, 0.1)


def test_a_bad_range_names_its_option():
    with pytest.raises(ParameterError, match="--gear is empty"):
        robot_grid_options(_parsed("--gear", " "))
