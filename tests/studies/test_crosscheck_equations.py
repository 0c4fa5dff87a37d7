"""The cross-check: MuJoCo equals eq. 2-9 to machine precision; the printed text has five typos."""

import json
import subprocess
import sys

import numpy as np
import pytest

from brachiation_mj.cli.main import main
from brachiation_mj.studies import crosscheck_equations as crosscheck


@pytest.fixture(scope="module")
def report():
    return crosscheck.run(states=1000, seed=0)


def test_every_tolerance_met(report):
    assert report.states >= 1000
    assert report.mass_matrix_max_rel_err <= 1e-10
    assert report.bias_max_rel_err <= 1e-10
    assert report.forward_dynamics_max_rel_err <= 1e-10
    assert report.trajectory_max_abs_err_rad <= 1e-9
    assert report.energy_drift_rel_mujoco <= 1e-6
    assert report.energy_drift_rel_analytic <= 1e-6
    assert report.passed, report.failures


def test_exactly_the_five_typos_of_the_spec(report):
    found = {t["term"] for t in report.printed_typos}
    assert found == {"eq. 2-9", "A12 = A21", "A13, A31", "W1", "eqs. 3-2, 3-3"}
    assert report.unexpected_disagreements == [] and report.missing_typos == []
    # The correct terms agree to machine precision, the typos are large.
    for term in report.printed_terms:
        if term.agrees:
            assert term.max_rel_err < 1e-13, term
        else:
            assert term.max_rel_err > 1e-2, term


def test_w1_typo_is_exactly_the_sign_of_the_joint_lump_term():
    from brachiation_mj.robot import dynamics, printed
    from brachiation_mj.robot.params import PAPER_ROBOT as p

    rng = np.random.default_rng(1)
    q = rng.uniform(-np.pi, np.pi, (100, 3))
    qd = rng.uniform(-20, 20, (100, 3))
    diff = printed.printed_bias_forces(q, qd)[:, 0] - dynamics.bias_forces(q, qd)[:, 0]
    np.testing.assert_allclose(diff, -2.0 * p.m0 * p.g * p.l1 * np.sin(q[:, 0]), atol=1e-12)


def test_a_wrong_model_is_caught():
    """A robot file with the wrong joint-lump mass fails the check (the check can fail)."""
    from brachiation_mj.robot.params import PAPER_ROBOT

    q, qd, u, qdd = crosscheck.sample_states(50, 0)
    truth = crosscheck.mujoco_terms(q, qd, u, qdd, PAPER_ROBOT.replace(m0=0.27))
    from brachiation_mj.robot import dynamics

    assert crosscheck.rel_err(dynamics.mass_matrix(q), truth["A"]) > 1e-3


def test_seeded_and_reproducible():
    a = crosscheck.sample_states(10, 7)
    b = crosscheck.sample_states(10, 7)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)
    q = a[0]
    assert q.min() >= -np.pi and q.max() < np.pi
    assert np.abs(a[1]).max() <= 20.0


def test_cli_json(capsys):
    assert main(["crosscheck", "--json", "--states", "1000"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in (
        "states",
        "mass_matrix_max_rel_err",
        "bias_max_rel_err",
        "forward_dynamics_max_rel_err",
        "trajectory_max_abs_err_rad",
        "energy_drift_rel",
        "printed_typos",
    ):
        assert key in out
    assert out["states"] == 1000 and out["passed"] is True
    assert len(out["printed_typos"]) == 5
    assert all({"term", "max_rel_err"} <= set(t) for t in out["printed_typos"])


def test_cli_table_and_bad_input():
    res = subprocess.run(
        [sys.executable, "-m", "brachiation_mj.cli.main", "crosscheck", "--states", "200"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 0, res.stderr
    assert "mass matrix A" in res.stdout and "Typos found: 5" in res.stdout and "PASS" in res.stdout
    res = subprocess.run(
        [sys.executable, "-m", "brachiation_mj.cli.main", "crosscheck", "--states", "0"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert res.returncode == 2 and "--states must be >= 1, got 0" in res.stderr
