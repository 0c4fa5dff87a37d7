"""--params and --plant: parameter files read before any work, the paper's robot unchanged without them."""

from __future__ import annotations

import pytest

from brachiation_mj.cli.main import main
from brachiation_mj.cli.plant_options import planner_overrides, simulated_plant
from brachiation_mj.sysid.params_file import save_params
from brachiation_mj.sysid.plant import PAPER_PLANT

BAD = 'format = "brachiation_mj.params"\nversion = 1\n[robot]\nm1 = "heavy"\n'


@pytest.fixture
def no_work(monkeypatch):
    """Every planner, episode runner and physics step raises: reaching one is a test failure."""

    def refuse(*args, **kwargs):
        raise AssertionError("work started before the parameter file was checked")

    import mujoco

    from brachiation_mj.planning import collocation, paper_method, plan_cache
    from brachiation_mj.sim import gait
    from brachiation_mj.studies import robustness
    from brachiation_mj.suite import reference

    for module, name in (
        (plan_cache, "plan"),
        (collocation, "solve"),
        (paper_method, "find"),
        (reference, "evaluate"),
        (gait, "run_gait"),
        (gait, "evaluate_gait"),
        (robustness, "evaluate_many"),
        (robustness, "replay"),
        (mujoco, "mj_step"),
    ):
        monkeypatch.setattr(module, name, refuse)


@pytest.mark.parametrize(
    "command, option",
    [
        ("find", "--params"),
        ("simulate", "--params"),
        ("simulate", "--plant"),
        ("ladder", "--params"),
        ("ladder", "--plant"),
        ("robustness", "--params"),
        ("robustness", "--plant"),
    ],
)
def test_malformed_parameter_file_is_refused_before_any_simulation(tmp_path, capsys, no_work, command, option):
    bad = tmp_path / "bad.toml"
    bad.write_text(BAD)
    out = ["--out", str(tmp_path / "find")] if command == "find" else []
    assert main([command, option, str(bad), *out]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"brachiation-mj {command}: error: {bad}: robot.m1 must be a number, got 'heavy'"]


def test_find_has_no_plant_option(capsys):
    with pytest.raises(SystemExit):
        main(["find", "--plant", "x.toml"])
    assert "unrecognized arguments: --plant" in capsys.readouterr().err


def test_the_papers_robot_adds_no_planner_option_and_no_task_params():
    assert planner_overrides(PAPER_PLANT) == {}
    assert simulated_plant(PAPER_PLANT) is None
    other = PAPER_PLANT.with_values({"m1": 0.5})
    assert planner_overrides(other) == {"robot": other.robot, "motor": other.motor}
    assert simulated_plant(other) is other
    delayed = PAPER_PLANT.with_values({"delay": 0.004})
    assert planner_overrides(delayed) == {} and simulated_plant(delayed) is delayed


def test_a_trajectory_planned_for_another_robot_is_refused_with_params(tmp_path, capsys, least_effort_path):
    path = least_effort_path
    other = save_params(PAPER_PLANT.with_values({"m1": 0.5}), tmp_path / "other.toml")
    assert main(["simulate", "--trajectory", str(path), "--params", str(other), "--episodes", "1", "--json"]) == 2
    assert "the trajectory was planned for another robot" in capsys.readouterr().err
