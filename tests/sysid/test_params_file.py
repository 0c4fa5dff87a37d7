"""The parameter file: exact round trip, defaults, and a malformed file refused naming the key."""

from __future__ import annotations

import pytest

from brachiation_mj.errors import ParameterError
from brachiation_mj.robot.params import PAPER_MOTOR, PAPER_ROBOT
from brachiation_mj.sysid.params_file import ParamsFileError, load_params, parse_params, save_params
from brachiation_mj.sysid.plant import PAPER_PLANT, Plant, expand_groups


def test_round_trip_is_exact(tmp_path):
    plant = PAPER_PLANT.with_values(
        {
            "m1": 0.4712345678901234,
            "a2": 0.0541,
            "I3": 2.93e-3 * 1.1,
            "mu1": 1e-7,
            "R2": 17.123456789,
            "Kt3": 0.0451,
            "delay": 0.0047,
        }
    )
    back = load_params(save_params(plant, tmp_path / "p.toml"))
    assert back == plant
    assert back.value("R2") == pytest.approx(17.123456789, rel=1e-15)
    assert back.value("Kt3") == pytest.approx(0.0451, rel=1e-15)


def test_defaults_are_the_papers():
    plant = parse_params("[robot]\nm1 = 0.5\n[motor]\ngear_ratio = 30.0\n[motor.U3]\nrated_voltage = 12.0\n")
    assert plant.robot == PAPER_ROBOT.replace(m1=0.5)
    assert plant.motors[0] == PAPER_MOTOR.replace(gear_ratio=30.0)
    assert plant.motors[1] == PAPER_MOTOR.replace(gear_ratio=30.0, rated_voltage=12.0)
    assert plant.delay == 0.0
    assert parse_params("") == Plant()


@pytest.mark.parametrize(
    "text, message",
    [
        ("[robot]\nmass1 = 0.5\n", "unknown key robot.mass1"),
        ("[robot]\nm1 = 'heavy'\n", "robot.m1 must be a number"),
        ("[robot]\nm1 = -0.5\n", r"\[robot\] m1 must be a finite number > 0"),
        ("[robot]\na1 = 0.4\n", "a1=0.4 m puts the centre of mass outside its link"),
        ("[motor.U2]\nvoltage = 24.0\n", "unknown key motor.U2.voltage"),
        ("[sensing]\ndelay = -0.001\n", "delay must be"),
        ("[sensing]\nlag = 0.001\n", "unknown key sensing.lag"),
        ("[planner]\nx = 1\n", "unknown key 'planner'"),
        ("version = 2\n", "version 2 is not supported"),
        ("[robot\nm1 = 1\n", "not valid TOML"),
    ],
)
def test_malformed_file_is_refused_naming_the_key(text, message):
    with pytest.raises(ParamsFileError, match=message):
        parse_params(text)


def test_missing_file_and_unknown_parameter(tmp_path):
    with pytest.raises(ParamsFileError, match="parameter file not found"):
        load_params(tmp_path / "none.toml")
    with pytest.raises(ParameterError, match="unknown parameter or group 'mass'"):
        expand_groups("mass,coms")
    assert expand_groups("coms,delay,m1") == ["m1", "a1", "a2", "a3", "delay"]
