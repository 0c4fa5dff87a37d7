"""The main job (`brachiation-mj demo`): every stage's outputs, and atomic replacement."""

import json
import math
import os
import stat

import imageio.v3 as iio
import pytest

from brachiation_mj.robot.params import PAPER_ROBOT, bar_spacing
from brachiation_mj.studies import demo


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo") / "outputs"
    out.mkdir()
    (out / "stale.txt").write_text("from an earlier run")
    return demo.run_demo(out)


@pytest.mark.slow
def test_report_has_every_stage(result):
    report = json.loads((result.out_dir / "report.json").read_text())
    assert report["crosscheck"]["passed"] is True
    f = report["feasibility_0.7s"]
    assert f["feasible"] is False and f["least_violation_nm"] > 0.05
    lo, hi = f["window_s"]
    assert lo < f["least_effort_T_s"] < hi < 0.7
    assert report["collocation_auto"]["feasible"] is True
    assert report["paper_method"]["feasible"] is True  # inside the envelope, but not at rest:
    assert report["paper_method"]["end_velocity_max_abs"] > 0.1
    assert report["track_least_effort"]["hook2_distance_m"] < 0.005
    assert report["track_least_effort"]["hook2_speed_mps"] < 0.05
    assert report["episode"]["grasped"] is True
    lad = report["ladder"]
    assert lad["reached_end"] and lad["swings_completed"] == 20 and len(lad["swings"]) == 20
    assert [s["hand"] for s in lad["swings"]] == [2, 1] * 10
    # electrical input over m g d (seed 0 measured 0.086) above the joints' mechanical work
    # (0.058): the windings' copper loss is the difference; d is the 20 gaps of X0
    r = PAPER_ROBOT
    mgd = (r.m0 + r.m1 + r.m2 + r.m3) * r.g * lad["distance_m"]
    assert lad["distance_m"] == pytest.approx(20 * bar_spacing(), rel=1e-12)
    assert lad["cost_of_transport"] == pytest.approx(lad["electrical_energy_j"] / mgd, rel=1e-12)
    assert lad["mechanical_cost_of_transport"] == pytest.approx(lad["positive_work_j"] / mgd, rel=1e-12)
    assert 0 < lad["positive_work_j"] < lad["electrical_energy_j"]
    assert lad["cost_of_transport"] < 0.15
    md = (result.out_dir / "report.md").read_text()
    assert "Can these motors make the 0.7 s swing?" in md and "**No.**" in md
    assert "## 5. Brachiating a ladder" in md and "| 19 | 1 | 19 -> 21 |" in md


@pytest.mark.slow
def test_outputs_replace_the_old_directory(result):
    names = {p.name for p in result.out_dir.iterdir()}
    assert "stale.txt" not in names
    for name in (
        "report.md",
        "report.json",
        "crosscheck.txt",
        "least_effort.npz",
        "paper.npz",
        "swing_stick.mp4",
        "swing_stick_4x.mp4",
        "swing_stick.gif",
        "swing_realistic.mp4",
        "swing_realistic_4x.mp4",
        "stick_diagram.png",
        "least_effort_fig3_torques.png",
        "paper_fig7_stick.png",
        "ladder.json",
    ):
        assert name in names, name
    assert not [p for p in result.out_dir.parent.iterdir() if p.name.startswith(".outputs")]


@pytest.mark.slow
def test_outputs_readable_by_others(result):
    """Modes as the umask gives new files (0644 / 0755 under 022), not mkstemp's 0600 / 0700."""
    umask = os.umask(0o022)
    os.umask(umask)
    assert stat.S_IMODE(result.out_dir.stat().st_mode) == 0o777 & ~umask
    for path in result.out_dir.iterdir():
        assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask, path.name


@pytest.mark.slow
def test_slow_motion_videos(result):
    videos = result.report["videos"]
    for style in ("stick", "realistic"):
        real, slow = videos[f"swing_{style}.mp4"], videos[f"swing_{style}_4x.mp4"]
        assert real["slowmo"] == 1.0 and slow["slowmo"] == 4.0
        assert slow["motion_time_s"] == real["motion_time_s"] and slow["fps"] == real["fps"]
        for info in (real, slow):  # the frame rule of brachiation_mj.render.video
            T, fps, factor, n = info["motion_time_s"], info["fps"], info["slowmo"], info["frames"]
            assert n == math.floor(T * factor * fps + 0.5) + 1
            assert abs((n - 1) / (fps * factor) - T) <= 0.5 / (fps * factor) + 1e-12
            assert info["duration_s"] == pytest.approx(n / fps, rel=1e-12)
        # four times the video for the same swing, to within the rounding of each count
        assert abs((slow["frames"] - 1) - 4 * (real["frames"] - 1)) <= 2


@pytest.mark.slow
def test_videos_decode(result):
    for name, (w, h) in (
        ("swing_stick.mp4", (1280, 720)),
        ("swing_realistic.mp4", (640, 360)),
        ("swing_stick_4x.mp4", (1280, 720)),
        ("swing_realistic_4x.mp4", (640, 360)),
    ):
        path = result.out_dir / name
        meta = iio.immeta(path)
        frames = iio.imread(path)
        info = result.report["videos"][name]
        assert frames.shape[0] == info["frames"] and frames.shape[1:3] == (h, w)
        assert meta["fps"] == pytest.approx(info["fps"])
        assert frames.std() > 5.0  # not blank


def test_interrupted_run_keeps_the_old_outputs(tmp_path):
    out = tmp_path / "outputs"
    out.mkdir()
    (out / "report.md").write_text("old results")

    def interrupt(done, total, stage):
        if stage == "paper method":
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        demo.run_demo(out, progress=interrupt)
    assert [p.name for p in out.iterdir()] == ["report.md"]
    assert (out / "report.md").read_text() == "old results"
    assert [p.name for p in tmp_path.iterdir()] == ["outputs"]


def test_ladder_section_of_the_report(gait_plans):
    """The report's ladder section (the demo's stage 5) from a short traversal: one row per swing."""
    from brachiation_mj.sim import gait

    lad = gait.run_gait(4, seed=0).to_dict()
    md = "\n".join(demo.format_ladder(lad))
    assert "## 5. Brachiating a ladder" in md and "**reached_end**: 2 swings" in md
    # tvlqr (the default) aims the tip 2.5 mm past the bar's axis (the seat), so the hook
    # meets the bar at 0.586 s, before the plan's 0.646 s end, and hand 1 at 0.678 s of 0.734 s
    assert "| 0 | 2 | 0 -> 2 | 0.2493 | 0.646 | 0.586 |" in md
    assert "| 1 | 1 | 1 -> 3 | 0.2493 | 0.734 | 0.678 |" in md
    assert "TVLQR on the full state" in md
    assert f"E/(m g d) {lad['cost_of_transport']:.3f}" in md
