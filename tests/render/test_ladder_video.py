"""The ladder video (render/ladder_video.py): the frame-count rule, a camera that follows the shoulder
while the bars pass, numbered bars, the overlay's swing bookkeeping, atomic writes, bad input,
and `brachiation-mj ladder --video`. A 4-bar traversal (2 swings, 1.35 s) at 480x270."""

from __future__ import annotations

import json

import imageio.v3 as iio
import numpy as np
import pytest

from brachiation_mj import render  # noqa: I001  (imports brachiation_mj.gl_backend before mujoco)
from brachiation_mj.errors import ParameterError, StateError
from brachiation_mj.render import ladder_video as L
from brachiation_mj.render.scene import BAR_RGB, DOT_RGB, LINK_RGB
from brachiation_mj.robot.params import bar_spacing
from brachiation_mj.sim import gait
from brachiation_mj.sim import traversal as tv

W, H = 480, 270
FAST = L.LadderVideoOptions(width=W, height=H, overlay=False)


@pytest.fixture(scope="module")
def traversal(gait_plans):
    """(GaitResult, LadderRecording) of the 4-bar ladder at seed 0 (plans from the session)."""
    return L.record_gait(4, seed=0)


@pytest.fixture(scope="module")
def frames(traversal, tmp_path_factory):
    """Every frame of the default-speed (2x) video at 480x270 without the overlay, and its info."""
    _, rec = traversal
    images = []
    info = L.render_ladder(
        rec, tmp_path_factory.mktemp("ladder") / "ladder.mp4", FAST, on_frame=lambda k, im: images.append(im)
    )
    return info, images


def _near(image, rgb, tol=40) -> np.ndarray:
    return np.abs(image.astype(int) - np.asarray(rgb) * 255).max(axis=-1) < tol


def test_recording_is_the_traversal(traversal):
    result, rec = traversal
    a = rec.arrays()
    assert result.reached_end and rec.status == "reached_end" and rec.n_swings == 2
    dt = rec.model.opt.timestep
    # one sample per physics step, from the first step to the catch on bar 3
    assert len(rec) == round(result.sim_time_s / dt)
    np.testing.assert_allclose(np.diff(a["t"]), dt, rtol=1e-9)
    assert a["t"][-1] == pytest.approx(result.sim_time_s, abs=1e-12)
    swings = result.outcome.swings
    for s in swings:  # the swing bookkeeping switches when the rear hand lets go
        k = np.searchsorted(a["t"], s.start_time_s + 0.5 * dt)
        assert (a["swing"][k], a["hand"][k], a["from_bar"][k], a["to_bar"][k]) == (
            s.index,
            s.hand,
            s.from_bar,
            s.to_bar,
        )
        assert tv.PHASES[a["phase"][k]] == "swing"
    grasp = np.searchsorted(a["t"], swings[0].start_time_s + swings[0].grasp_time_s + 0.5 * dt)
    assert tv.PHASES[a["phase"][grasp]] == "dwell"
    np.testing.assert_allclose(rec.bars_xz[:, 0], np.arange(-1, 3) * bar_spacing(), atol=1e-9)


def test_frame_count_rule(traversal, frames, tmp_path):
    """round(T slowmo fps) + 1 frames, in the file as promised; 2x and 30 fps by default."""
    _, rec = traversal
    info, images = frames
    assert (info.fps, FAST.slowmo) == (30.0, 2.0)
    # 1.366 s of the default (tvlqr) traversal: 83 frames (aimed at the bar's axis rather than
    # 2.5 mm into the hook its catches came later, 1.524 s and 92 frames; the PD's 1.348 s gave 82)
    assert info.frames == round(rec.duration * 2.0 * 30.0) + 1 == len(images) == 83
    video = iio.imread(info.path, index=None)
    assert video.shape == (info.frames, H, W, 3)
    gif = L.render_ladder(
        rec, tmp_path / "l.gif", L.LadderVideoOptions(width=96, height=54, slowmo=1, overlay=False, bar_numbers=False)
    )
    assert gif.fps == 25.0 and gif.frames == round(rec.duration * 25.0) + 1
    assert iio.imread(gif.path).shape[0] == gif.frames


def test_camera_follows_the_shoulder_while_the_bars_move(traversal, frames):
    """In every frame the shoulder's dot and the robot's centroid lie in the middle third of the
    frame; the camera's x is the smoothed shoulder x; bar 1 moves across the frame by the
    distance the camera travelled (most of the robot's 2 X), drawn where the camera puts it."""
    _, rec = traversal
    info, images = frames
    fr = L.LadderFrames(rec, FAST, None)
    times = render.frame_times(rec.duration, info.fps, FAST.slowmo)
    assert np.abs(fr.points[:, 1, 0] - fr.camera_x).max() < 0.1  # never more than 10 cm behind
    bar1 = []
    for t, image in zip(times, images):
        dot = np.argwhere(_near(image, DOT_RGB, 30))
        robot = np.argwhere(_near(image, LINK_RGB[0]) | _near(image, LINK_RGB[1]) | _near(image, LINK_RGB[2]))
        assert len(dot) > 20 and len(robot) > 100
        for cols in (dot[:, 1], robot[:, 1]):
            assert W / 3 < cols.mean() < 2 * W / 3, (t, cols.mean())
        _, _, cx = fr.sample(float(t))
        col, row = fr.to_pixel(rec.bars_xz[1], cx)
        ring = np.argwhere(_near(image, BAR_RGB, 30))
        near = ring[np.hypot(ring[:, 0] - row, ring[:, 1] - col) < 6]
        # bar 1's ring (3 px radius; a hook may cover part of it) where the moving camera puts it
        assert len(near) >= 3 and abs(near[:, 1].mean() - col) < 2.0, (t, col, row, near)
        bar1.append(col)
    travelled = (fr.camera_x[-1] - fr.camera_x[0]) * H / fr.extent
    assert bar1[0] - bar1[-1] == pytest.approx(travelled, abs=2.0)
    # the shoulder advanced ~2 X (0.5 m, 166 px); the smoothing holds the ends, so on this short
    # ladder the camera covers 3/4 of that (112 px)
    shoulder = (fr.points[-1, 1, 0] - fr.points[0, 1, 0]) * H / fr.extent
    assert shoulder > 1.8 * bar_spacing() * H / fr.extent and travelled > 0.7 * shoulder


def test_bars_are_numbered(traversal):
    """The numbers change pixels just above each visible bar and nowhere else, and differ."""
    _, rec = traversal
    t = 0.3
    numbered = L.render_ladder_image(rec, t, FAST)
    plain = L.render_ladder_image(rec, t, L.LadderVideoOptions(width=W, height=H, overlay=False, bar_numbers=False))
    diff = np.abs(numbered.astype(int) - plain.astype(int)).max(axis=-1) > 40
    fr = L.LadderFrames(rec, FAST, None)
    _, _, cx = fr.sample(t)
    visible = fr.visible_bars(cx)
    assert visible == [0, 1, 2, 3]
    boxes = np.zeros_like(diff)
    crops = []
    for i in visible:
        col, row = fr.to_pixel(rec.bars_xz[i] + [0.0, L.LABEL_HEIGHT_M], cx)
        r, c = int(round(row)), int(round(col))
        box = (slice(max(r - 16, 0), r + 4), slice(c - 10, c + 10))
        assert diff[box].sum() > 5, i
        boxes[box] = True
        crops.append(diff[box])
    assert not (diff & ~boxes).any()
    assert all(not np.array_equal(crops[0], c) for c in crops[1:])


def test_overlay_states_swing_hand_and_speed(traversal):
    result, rec = traversal
    fr = L.LadderFrames(rec, L.LadderVideoOptions(), None)
    s1 = result.outcome.swings[1]
    t = s1.start_time_s + 0.2 - rec.arrays()["t"][0]
    left, right = fr.overlay(t, fr.index(t))
    assert left.split("\n") == ["time", "playback", "swing", "hand", "U2", "U3"]
    lines = right.split("\n")
    assert lines[1] == "2x slow motion" and lines[2] == "2 of 2" and lines[3] == "1 swinging, bar 1 -> 3"
    assert lines[0] == f"{t + rec.arrays()['t'][0]:.3f} s"
    k = fr.index(t)
    u2, v2 = rec.arrays()["torque"][k][0], rec.arrays()["volts"][k][0]
    assert lines[4] == f"{u2:+.3f} N m  {v2:+5.1f} V"
    dwell = s1.start_time_s - 0.05 - rec.arrays()["t"][0]
    assert fr.overlay(dwell, fr.index(dwell))[1].split("\n")[2:4] == ["1 of 2 caught", "both hold (dwell)"]
    end = fr.overlay(rec.duration, fr.index(rec.duration))[1].split("\n")
    assert end[3] == "reached end"


@pytest.mark.parametrize("error", [RuntimeError, KeyboardInterrupt])
def test_interrupted_render_leaves_no_file(traversal, tmp_path, error):
    _, rec = traversal

    def stop(k, image):
        if k == 5:
            raise error("stop")

    with pytest.raises(error):
        L.render_ladder(rec, tmp_path / "ladder.mp4", FAST, on_frame=stop)
    assert list(tmp_path.iterdir()) == []


def test_bad_input(traversal, tmp_path):
    _, rec = traversal
    for slowmo in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(ParameterError, match="slowmo"):
            L.LadderVideoOptions(slowmo=slowmo)
    with pytest.raises(ParameterError, match="even width and height"):
        L.render_ladder(rec, tmp_path / "x.mp4", L.LadderVideoOptions(width=481, height=270))
    with pytest.raises(ParameterError, match="must divide 100"):
        L.render_ladder(rec, tmp_path / "x.gif", L.LadderVideoOptions(fps=30))
    with pytest.raises(ParameterError, match=r"\.mp4 or \.gif"):
        L.render_ladder(rec, tmp_path / "x.avi", FAST)
    with pytest.raises(ParameterError, match="outside"):
        L.render_ladder(rec, tmp_path / "x.mp4", L.LadderVideoOptions(width=4000, height=270))
    with pytest.raises(ParameterError, match="width"):
        L.LadderVideoOptions(width=480.0)
    with pytest.raises(ParameterError, match="ghost_window_s"):
        L.LadderVideoOptions(ghost_window_s=-0.1)
    with pytest.raises(ParameterError, match="LadderRecording"):
        L.render_ladder("recording.npz", tmp_path / "x.mp4")
    with pytest.raises(StateError, match="nothing recorded"):
        L.render_ladder(L.LadderRecording(rec.model, 4, rec.bars_xz), tmp_path / "x.mp4")
    with pytest.raises(ParameterError, match="t must be"):
        L.render_ladder_image(rec, rec.duration + 1.0, FAST)
    assert list(tmp_path.iterdir()) == []


def test_recorder_keeps_the_first_episode(gait_plans):
    recorder = L.LadderRecorder()
    ev = gait.evaluate_gait(2, seed=0, bars=3, frame_callback=recorder)
    first = ev.results[0]
    assert len(recorder.recording) == round(first.sim_time_s / recorder.recording.model.opt.timestep)


def test_cli_ladder_video(gait_plans, tmp_path, capsys):
    from brachiation_mj.cli.main import main

    out = tmp_path / "ladder.mp4"
    rc = main(["ladder", "--bars", "3", "--video", str(out), "--video-size", "192x108", "--json"])
    captured = capsys.readouterr()
    assert rc == 0 and captured.err == ""  # silent with --json
    d = json.loads(captured.out)
    video = d["video"]
    assert video["path"] == str(tmp_path / "ladder_2x.mp4") and (tmp_path / "ladder_2x.mp4").is_file()
    assert video["frames"] == round(video["motion_time_s"] * 2 * 30) + 1 and video["slowmo"] == 2.0
    assert not out.exists()
    rc = main(["ladder", "--bars", "3", "--video", str(tmp_path / "x.mp4"), "--slowmo", "0"])
    assert rc == 2 and "--slowmo must be a finite number > 0, got 0.0" in capsys.readouterr().err
    rc = main(["ladder", "--bars", "3", "--video", str(tmp_path / "x.mp4"), "--video-size", "191x108"])
    assert rc == 2 and "even width and height" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ladder_2x.mp4"]
