"""``brachiation-mj find`` / ``track``: outputs and bad input."""

import json
from pathlib import Path

import numpy as np
import pytest

from brachiation_mj.cli.main import main


def test_find_bad_T_writes_nothing(tmp_path, capsys):
    out = tmp_path / "out"
    # the paper's method simulates whole DT steps (collocation takes any T > 0)
    assert main(["find", "--method", "paper", "--T", "0.7001", "--out", str(out), "--json"]) == 2
    assert "0.7001" in capsys.readouterr().err
    assert not out.exists()
    assert main(["find", "--T", "-0.7", "--out", str(out), "--json"]) == 2
    assert "-0.7" in capsys.readouterr().err
    assert not out.exists()


def test_an_output_folder_never_replaces_a_file_and_is_checked_before_the_work(tmp_path, capsys, monkeypatch):
    """--out naming a file, a place inside a file, or the current folder: one line naming it,
    exit status 2, at once (before the search), and nothing of the user's replaced."""
    mine = tmp_path / "f"
    mine.write_text("keep me")
    cases = [
        (mine, "is a file; it must be a folder"),
        (mine / "sub", "cannot be written: "),
        (tmp_path, "is the current folder or holds it"),
    ]
    monkeypatch.chdir(tmp_path)
    for out, message in cases:
        assert main(["find", "--method", "paper", "--T", "0.7", "--out", str(out), "--json"]) == 2
        err = capsys.readouterr().err
        assert message in err and "Traceback" not in err and str(out) in err
    assert [p.name for p in tmp_path.iterdir()] == ["f"] and mine.read_text() == "keep me"


def test_find_bad_margin(tmp_path, capsys):
    assert main(["find", "--margin", "1.5", "--out", str(tmp_path / "o")]) == 2
    assert "1.5" in capsys.readouterr().err


def test_track_simulate_and_robustness_refuse_a_swing_of_another_gap(
    tmp_path, capsys, least_effort, mirrored_least_effort
):
    """They run the swing task's scene (hand 2 across X0, level): a swing planned for another
    gap or the other hand is refused naming both, not tracked to a meaningless figure."""
    import dataclasses

    from brachiation_mj.errors import ParameterError
    from brachiation_mj.sim.verification import track
    from brachiation_mj.studies import robustness as rb
    from brachiation_mj.studies.robustness_conditions import condition
    from brachiation_mj.suite import load
    from brachiation_mj.suite.reference import ReferencePolicy

    own = least_effort.trajectory
    assert own.info["gap"]["spacing_rear_m"] == own.info["gap"]["spacing_front_m"]  # the default gap passes:
    ReferencePolicy(load("brachiation", "swing_grasp").physics, own)
    gap = dict(own.info["gap"], spacing_rear_m=0.23, spacing_front_m=0.26)
    other = dataclasses.replace(own, info=dict(own.info, gap=gap))
    message = (
        r"runs the swing task's scene \(hand 2 across X0 = 0.24934 m both ways, the bars level, the body "
        r"untilted\), but this trajectory was planned for hand 2, spacings \(0.23000, 0.26000\) m"
    )
    with pytest.raises(ParameterError, match="the verification " + message):
        track(other)
    with pytest.raises(ParameterError, match="the reference policy " + message):
        ReferencePolicy(load("brachiation", "swing_grasp").physics, other)
    with pytest.raises(ParameterError, match="the robustness study " + message):
        rb.evaluate_many(other, [("pd", "nominal", condition("nominal"))], 1, workers=0)
    with pytest.raises(ParameterError, match=r"jobs is empty: give at least one \(controller, label, Scenario\)"):
        rb.evaluate_many(own, [], 1, workers=0)
    with pytest.raises(ParameterError, match="planned for hand 1"):
        track(mirrored_least_effort.trajectory)
    for i, traj in enumerate((other, mirrored_least_effort.trajectory)):
        path = traj.save(tmp_path / f"other{i}.npz")
        for argv in (["track", "--trajectory", str(path)], ["simulate", "--trajectory", str(path), "--episodes", "1"]):
            assert main([*argv, "--json"]) == 2
            err = capsys.readouterr().err
            assert "but this trajectory was planned for hand" in err and "Traceback" not in err


def test_track_malformed_file(tmp_path, capsys):
    bad = tmp_path / "bad.npz"
    np.savez(bad, t=np.zeros(3))
    assert main(["track", "--trajectory", str(bad)]) == 2
    assert "bad.npz" in capsys.readouterr().err


def test_find_and_track(tmp_path, capsys, least_effort):
    out = tmp_path / "out"
    T = f"{least_effort.T:.3f}"
    assert main(["find", "--T", T, "--out", str(out), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["feasible"] and s["T"] == float(T) and s["E2"] < 1e-9
    assert abs(s["effort"] - least_effort.effort_n2m2s) < 1e-9
    assert main(["track", "--trajectory", s["trajectory_file"], "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["hook2_distance_m"] < 0.005 and r["hook2_speed_mps"] < 0.05


def test_find_bad_hand_and_gap_write_nothing(tmp_path, capsys):
    """A hand that is not 1 or 2, a gap no posture reaches, NaN, a bad dock time: exit 2,
    the message names the value, nothing written."""
    out = tmp_path / "out"
    for argv, word in (
        (["--hand", "3"], "3"),
        (["--spacing", "0.7"], "0.7"),
        (["--spacing", "nan"], "nan"),
        (["--height", "0,0.6"], "0.6"),
        (["--height", "a,b"], "a,b"),
        (["--dock-time", "-0.1"], "-0.1"),
        (["--method", "paper", "--hand", "1"], "--hand"),
        (["--tilt", "-50"], "-50"),
        (["--tilt", "0,x"], "0,x"),
        (["--tilt", "nan"], "nan"),
        (["--method", "paper", "--tilt", "5"], "--tilt"),
    ):
        assert main(["find", *argv, "--out", str(out), "--json"]) == 2
        assert word in capsys.readouterr().err
        assert not out.exists()


def test_find_tilted_start(tmp_path, capsys, least_effort):
    """``--tilt=-11.459,0`` (degrees: the body turned back 0.2 rad at the start): the trajectory
    starts in the posture so turned, both hooks where the hanging posture has them, and ends
    hanging."""
    from brachiation_mj.planning.trajectory import Trajectory
    from brachiation_mj.robot.params import FINAL_POSTURE, INITIAL_POSTURE

    out = tmp_path / "out"
    T = f"{least_effort.T:.3f}"
    assert main(["find", "--T", T, "--tilt=-11.459156,0", "--out", str(out), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["feasible"]
    traj = Trajectory.load(s["trajectory_file"])
    np.testing.assert_allclose(traj.q[0], np.array(INITIAL_POSTURE) + np.array([0.0, 0.2, -0.2]), atol=1e-7)
    np.testing.assert_allclose(traj.q[-1], FINAL_POSTURE, atol=1e-12)
    assert traj.info["gap"]["tilt_start_rad"] == pytest.approx(-0.2, abs=1e-7)


def test_values_starting_with_a_minus_reach_the_commands_own_checks(tmp_path, capsys):
    """``--T -0.1,0.5`` is a value (argparse alone took it for an option and said "expected
    one argument"): the command's own check names it."""
    assert main(["find", "--T", "-0.1,0.5", "--out", str(tmp_path / "o"), "--json"]) == 2
    assert "T must be a number of seconds, got '-0.1,0.5'" in capsys.readouterr().err
    assert main(["sweep", "--T", "-0.1:0.5:0.1", "--spacing", "0.25", "--out", str(tmp_path / "a.zarr")]) == 2
    assert "T must be > 0, got -0.1" in capsys.readouterr().err
    assert main(["find", "--tilt", "-99,0", "--out", str(tmp_path / "o"), "--json"]) == 2
    assert "--tilt (start) must be within" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_a_second_find_reads_the_plan_and_figures_of_the_first(tmp_path, capsys, monkeypatch, least_effort):
    """The second find with the same inputs solves nothing: its swing, summary figures and PNG
    files (--figures) are the first one's, byte for byte, and it says it was read from disk;
    --no-plan-cache solves again and gives the same swing; without --figures no PNG is drawn."""
    from brachiation_mj.planning import collocation

    monkeypatch.setenv("BRACHIATION_MJ_CACHE_DIR", str(tmp_path / "cache"))
    T = f"{least_effort.T:.3f}"
    argv = ["find", "--T", T, "--solver-cache", "off", "--json", "--figures"]
    assert main([*argv, "--out", str(tmp_path / "a")]) == 0
    first = json.loads(capsys.readouterr().out)
    real, calls = collocation.solve, []
    monkeypatch.setattr(collocation, "solve", lambda *a, **k: calls.append(a) or real(*a, **k))
    assert main([*argv, "--out", str(tmp_path / "b")]) == 0
    second = json.loads(capsys.readouterr().out)
    assert calls == [] and first["cached"] is False and second["cached"] is True
    skip = {"wall_time_s", "cached", "trajectory_file", "figures"}
    assert {k: v for k, v in second.items() if k not in skip} == {k: v for k, v in first.items() if k not in skip}
    for name in ("fig3_torques.png", "fig7_stick.png", "trajectory.csv"):
        assert (tmp_path / "b" / name).read_bytes() == (tmp_path / "a" / name).read_bytes()
    assert main([*argv, "--no-plan-cache", "--out", str(tmp_path / "c")]) == 0
    third = json.loads(capsys.readouterr().out)
    assert len(calls) == 1 and third["cached"] is False and third["effort"] == first["effort"]
    assert len(first["figures"]) == 5 and all(Path(f).is_file() for f in first["figures"])
    assert main([*argv[:-1], "--out", str(tmp_path / "d")]) == 0
    fourth = json.loads(capsys.readouterr().out)
    assert fourth["figures"] == [] and fourth["effort"] == first["effort"]
    assert sorted(p.name for p in (tmp_path / "d").iterdir()) == ["summary.json", "trajectory.csv", "trajectory.npz"]
