"""``brachiation-mj simulate``: thin CLI over brachiation_mj.suite.reference."""

from __future__ import annotations

import json

from brachiation_mj.cli.main import main


def test_bad_episodes_is_an_error(capsys, tmp_path):
    assert main(["simulate", "--episodes", "0", "--trajectory", str(tmp_path / "x.npz")]) == 2
    assert "--episodes must be >= 1, got 0" in capsys.readouterr().err


def test_seeds_out_of_range_and_bad_sizes_are_errors(capsys, tmp_path):
    """Every episode's seed must fit the 32 bits gymnasium and SB3 take; a size of 0 pixels is
    no size. One line naming the value, before any work (the trajectory is not even read)."""
    missing = str(tmp_path / "x.npz")
    assert main(["simulate", "--seed", "4294967296", "--trajectory", missing]) == 2
    assert "--seed must be <= 4294967295, got 4294967296" in capsys.readouterr().err
    assert main(["simulate", "--seed", "4294967295", "--episodes", "2", "--trajectory", missing]) == 2
    assert "would use seeds up to 4294967296, above 4294967295" in capsys.readouterr().err
    assert main(["crosscheck", "--seed", "-1"]) == 2
    assert "seed must be >= 0, got -1" in capsys.readouterr().err
    assert main(["render", "--trajectory", missing, "--out", str(tmp_path / "v.gif"), "--size", "0x0"]) == 2
    assert "--size must be at least 1x1 pixels, got '0x0'" in capsys.readouterr().err
    assert main(["ladder", "--video", str(tmp_path / "l.mp4"), "--video-size", "640x0"]) == 2
    assert "--video-size must be at least 1x1 pixels, got '640x0'" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_missing_trajectory_file_is_an_error(capsys, tmp_path):
    assert main(["simulate", "--trajectory", str(tmp_path / "none.npz"), "--json"]) == 2
    assert "trajectory file not found" in capsys.readouterr().err


def test_json_output(capsys, least_effort_path):
    assert main(["simulate", "--trajectory", str(least_effort_path), "--episodes", "3", "--seed", "1", "--json"]) == 0
    captured = capsys.readouterr()
    data = json.loads(captured.out)
    assert data["episodes"] == 3 and data["success_rate"] == 1.0
    assert len(data["grasp_time_s"]) == round(3 * data["success_rate"])
    assert len(data["impact_speed_mps"]) == len(data["grasp_time_s"])
    assert captured.err == ""
