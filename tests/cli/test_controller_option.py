"""The tracking commands' --controller: the controllers by name, the default when not given."""

from __future__ import annotations

import pytest

from brachiation_mj.cli.main import build_parser
from brachiation_mj.control.choice import CONTROLLERS, DEFAULT_CONTROLLER


@pytest.mark.parametrize("command", [["track", "--trajectory", "s.npz"], ["simulate"], ["ladder"], ["demo"]])
def test_each_tracking_command_takes_the_controllers_and_defaults_to_the_default(command):
    parser = build_parser()
    assert parser.parse_args(command).controller == DEFAULT_CONTROLLER == "tvlqr"
    for name in CONTROLLERS:
        assert parser.parse_args([*command, "--controller", name]).controller == name


def test_another_name_is_refused(capsys):
    with pytest.raises(SystemExit):
        build_parser().parse_args(["track", "--trajectory", "s.npz", "--controller", "mpc"])
    assert "invalid choice: 'mpc' (choose from 'pd', 'tvlqr')" in capsys.readouterr().err
