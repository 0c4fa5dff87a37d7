"""The longest gap without flight: the continuation's search, the geometric limit, the command."""

import json
import math
from types import SimpleNamespace

import pytest

from brachiation_mj.cli.main import main
from brachiation_mj.errors import ParameterError
from brachiation_mj.planning.gaps import swing_gap
from brachiation_mj.robot.params import PAPER_ROBOT, bar_spacing
from brachiation_mj.robot.postures import REACH_MARGIN
from brachiation_mj.studies import longest_gap as L


def _fake_step(threshold, calls):
    """A solver whose swing is feasible up to ``threshold`` (m)."""

    def step(last, x):
        calls.append((last.spacing, x))
        return SimpleNamespace(feasible=x <= threshold, spacing=x)

    return step


def test_search_brackets_the_threshold_to_the_tolerance():
    calls = []
    cfg = L.GapSearchConfig(tolerance_m=1e-3, step_m=0.02)
    found = L.continue_along_spacing(
        0.25, SimpleNamespace(feasible=True, spacing=0.25), _fake_step(0.4137, calls), 0.58, cfg
    )
    assert found.spacing_m <= 0.4137 < found.first_infeasible_m
    assert found.first_infeasible_m - found.spacing_m <= 1e-3
    # each step starts from the last feasible swing, and never tries a spacing past a failed one
    assert all(last <= x for last, x in calls)
    assert found.result.spacing == found.spacing_m and found.solves == len(calls)


def test_search_stops_at_the_geometric_limit():
    calls = []
    cfg = L.GapSearchConfig(step_m=0.05)
    found = L.continue_along_spacing(
        0.25, SimpleNamespace(feasible=True, spacing=0.25), _fake_step(9.0, calls), 0.4, cfg
    )
    assert found.spacing_m == 0.4 and found.first_infeasible_m is None
    assert calls[-1][1] == 0.4


def test_a_failed_solve_counts_as_infeasible_and_the_budget_holds():
    cfg = L.GapSearchConfig(step_m=0.02, max_solves=3)
    found = L.continue_along_spacing(0.25, SimpleNamespace(feasible=True), lambda last, x: None, 0.58, cfg)
    assert found.spacing_m == 0.25 and found.solves == 3
    assert found.first_infeasible_m == pytest.approx(0.25 + 0.02 / 4)


def test_geometric_limit_is_the_last_spacing_a_posture_reaches():
    for hand in (1, 2):
        for dz in (0.0, 0.03, -0.05):
            x = L.geometric_limit(hand, dz)
            assert x == pytest.approx(math.sqrt((PAPER_ROBOT.l1 + PAPER_ROBOT.l2 - REACH_MARGIN) ** 2 - dz**2))
            swing_gap(hand, (x * (1 - 1e-9),) * 2, (0.0, dz))
            with pytest.raises(ParameterError, match="no hanging posture"):
                swing_gap(hand, (x * (1 + 1e-6),) * 2, (0.0, dz))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"hand": 3}, "hand must be 1 or 2, got 3"),
        ({"height_m": float("nan")}, "height.*nan"),
        ({"height_m": 0.6}, "0.6 m above"),
        ({"tolerance_m": -1e-3}, "tolerance"),
    ],
)
def test_bad_values_are_named(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        L.GapSearchConfig(**kwargs)


def test_a_spacing_no_posture_reaches_is_named():
    with pytest.raises(ParameterError, match="0.7"):
        L.check_gap_spacing(0.7, L.GapSearchConfig())
    with pytest.raises(ParameterError, match="nan"):
        L.check_gap_spacing(float("nan"), L.GapSearchConfig())


def test_a_real_coarse_search_finds_a_feasible_gap_past_x0(capsys):
    """A coarse real search (tolerance 4 cm): the longest gap of hand 2 is feasible, past X0."""
    assert main(["gap", "--hand", "2", "--tolerance", "0.04", "--step", "0.08", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["spacing_m"] > bar_spacing(PAPER_ROBOT) + 0.1
    assert out["first_infeasible_m"] is None or out["first_infeasible_m"] - out["spacing_m"] <= 0.04
    assert out["spacing_m"] < out["geometric_limit_m"] == pytest.approx(L.geometric_limit(2, 0.0))
    assert out["T_s"] > 0 and out["effort_n2m2s"] > 0


def test_gap_command_names_a_bad_hand(capsys):
    assert main(["gap", "--hand", "x"]) == 2
    assert "'x'" in capsys.readouterr().err
