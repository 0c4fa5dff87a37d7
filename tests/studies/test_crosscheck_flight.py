"""The flight cross-check: MuJoCo's free robot with no hand holding equals robot.flight."""

import json

import mujoco
import numpy as np
import pytest

from brachiation_mj.cli.main import main
from brachiation_mj.robot import flight
from brachiation_mj.robot.params import PAPER_ROBOT
from brachiation_mj.studies import crosscheck_flight as C


@pytest.fixture(scope="module")
def report():
    return C.run_flight(states=1000, seed=0)


def test_every_flight_tolerance_met(report):
    assert report.mass_matrix_max_rel_err <= 1e-9
    assert report.bias_max_rel_err <= 1e-9
    assert report.forward_dynamics_max_rel_err <= 1e-9
    assert report.released_hook_friction_max_nm == 0.0
    assert report.passed, report.failures


def test_a_wrong_flight_model_is_caught():
    q, qd, u = C.sample_flight_states(50, 1)
    truth = C.mujoco_flight_terms(q, qd, u, PAPER_ROBOT.replace(m0=0.27))
    assert C.rel_err(flight.forward_dynamics(q, qd, u), truth["qdd"]) > 1e-3


def test_flight_order_is_root_then_paper_angles():
    m = C.flight_model()
    assert list(C.flight_dofs(m)) == [0, 1, 2, 4, 3]
    assert m.neq > 0 and not np.any(mujoco.MjData(m).eq_active)


def test_crosscheck_flight_cli_json(capsys):
    assert main(["crosscheck", "--flight", "--json", "--states", "30"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["passed"] and out["states"] == 30
    assert out["forward_dynamics_max_rel_err"] <= 1e-9


def test_crosscheck_flight_and_ladder_are_exclusive(capsys):
    with pytest.raises(SystemExit):
        main(["crosscheck", "--flight", "--ladder"])
