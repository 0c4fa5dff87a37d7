"""Offscreen rendering: videos decode with the promised frames, size and fps; the hand is
where the camera projects it; a missing backend gives the documented error; an interrupted
render leaves no file."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import imageio.v3 as iio
import mujoco
import numpy as np
import pytest

from brachiation_mj import render  # noqa: I001  (imports brachiation_mj.gl_backend before mujoco)
from brachiation_mj.errors import ParameterError
from brachiation_mj.mjcf.conventions import set_state
from brachiation_mj.mjcf.loader import load_model
from brachiation_mj.planning.trajectory import Trajectory
from brachiation_mj.render.scene import BAR_RGB, DOT_RGB, LINK_RGB, TRAIL_RGB
from brachiation_mj.robot.dynamics import inverse_dynamics
from brachiation_mj.robot.params import (
    FINAL_POSTURE,
    INITIAL_POSTURE,
    PAPER_ROBOT,
    SWING_TIME,
    bar_spacing,
)

W, H = 640, 480
FPS = 30.0
#: Colours a stick-style pixel may show; index 2 is link 2's stick (the reaching arm).
PALETTE = np.vstack([[1.0, 1.0, 1.0], LINK_RGB, DOT_RGB, BAR_RGB, TRAIL_RGB]) * 255
ARM2 = 2


def swing(T: float = SWING_TIME, n: int = 35) -> Trajectory:
    """Initial to final posture along a cosine profile; torques from inverse dynamics."""
    t = np.linspace(0.0, T, n + 1)
    q0, q1 = np.array(INITIAL_POSTURE), np.array(FINAL_POSTURE)
    w = np.pi / T
    s, sd, sdd = (1 - np.cos(w * t)) / 2, w / 2 * np.sin(w * t), w**2 / 2 * np.cos(w * t)
    q, qd, qdd = (np.outer(x, q1 - q0) for x in (s, sd, sdd))
    q = q + q0
    u = np.asarray(inverse_dynamics(q, qd, qdd))[:, 1:]
    return Trajectory(t, q, qd, qdd, u, method="test-cosine")


def hand_pixel(model: mujoco.MjModel, q, width: int, height: int) -> tuple[int, int]:
    """(row, col) where hook2_tip projects through the orthographic ``side`` camera:
    image-plane offsets from the camera position along its right/up axes, scaled by
    height / fovy (an orthographic fovy is the visible height in metres)."""
    data = mujoco.MjData(model)
    set_state(model, data, q)
    cam = model.camera("side").id
    assert model.cam_projection[cam] == mujoco.mjtProjection.mjPROJ_ORTHOGRAPHIC
    rel = data.site("hook2_tip").xpos - data.cam_xpos[cam]
    right, up = data.cam_xmat[cam].reshape(3, 3)[:, 0], data.cam_xmat[cam].reshape(3, 3)[:, 1]
    scale = height / model.cam_fovy[cam]
    col = width / 2 + rel @ right * scale
    row = height / 2 - rel @ up * scale
    return int(np.floor(row)), int(np.floor(col))


def nearest_colour(pixel) -> int:
    return int(np.argmin(np.linalg.norm(PALETTE - np.asarray(pixel, float), axis=1)))


@pytest.fixture(scope="module")
def traj() -> Trajectory:
    return swing()


@pytest.fixture(scope="module")
def model(traj) -> mujoco.MjModel:
    return render.trajectory_model(traj)


@pytest.fixture(scope="module")
def stick_video(tmp_path_factory, traj):
    path = tmp_path_factory.mktemp("video") / "swing.mp4"
    raw = {}
    options = render.VideoOptions(width=W, height=H, fps=FPS)
    info = render.render_trajectory(traj, path, options, on_frame=lambda k, image: raw.setdefault(k, image))
    return path, info, raw


def test_frame_rule():
    t = render.frame_times(0.7, 60.0)
    assert len(t) == 43 and t[0] == 0.0 and t[-1] == pytest.approx(0.7, abs=1e-12)
    np.testing.assert_allclose(np.diff(t), 1 / 60, atol=1e-12)
    slow = render.frame_times(0.7, 60.0, slowmo=4.0)
    assert len(slow) == 169 and slow[-1] == pytest.approx(0.7, abs=1e-12)
    # 0.7 s at 25 fps is 17.5 frame intervals: rounded half up to 18, the last clipped to T
    odd = render.frame_times(0.7, 25.0)
    assert len(odd) == 19 and odd[-2] == pytest.approx(0.68) and odd[-1] == 0.7


def test_mp4_decodes_with_frames_size_fps(stick_video, traj):
    path, info, _ = stick_video
    frames = np.stack(list(iio.imiter(path)))
    n = len(render.frame_times(traj.T, FPS))
    assert n == 22 and info.frames == n
    assert frames.shape == (n, H, W, 3)
    assert iio.immeta(path)["fps"] == pytest.approx(FPS)
    for frame in (frames[0], frames[n // 2], frames[-1]):
        ink = np.any(frame < 200, axis=-1).mean()  # share of non-white pixels
        assert 0.01 < ink < 0.5, ink
        # every link's stick is there: at least 200 px within 40 of its colour
        for rgb in LINK_RGB * 255:
            assert (np.linalg.norm(frame - rgb, axis=-1) < 40).sum() > 200


@pytest.mark.parametrize("which", ["first", "last"])
def test_hand_pixel_shows_link2_stick(stick_video, traj, model, which):
    path, info, raw = stick_video
    k = 0 if which == "first" else info.frames - 1
    q = traj.q[0] if which == "first" else traj.q[-1]
    row, col = hand_pixel(model, q, W, H)
    # The exact render (before encoding): link 2's colour to within rounding.
    np.testing.assert_allclose(raw[k][row, col], LINK_RGB[1] * 255, atol=3)
    # The decoded H.264/yuv420p frame: link 2's colour is the nearest of the palette.
    frame = iio.imread(path, index=k)
    assert nearest_colour(frame[row, col]) == ARM2, frame[row, col]
    # The two hand positions are two bar spacings apart: 2 X = 0.4987 m at H / fovy px/m.
    other = hand_pixel(model, traj.q[-1] if which == "first" else traj.q[0], W, H)
    assert abs(other[1] - col) == pytest.approx(2 * bar_spacing(PAPER_ROBOT) * H / 0.9, abs=1)


def test_stick_diagram_png(tmp_path, traj, model):
    path = render.stick_diagram(traj, tmp_path / "fig7.png", render.VideoOptions(width=W, height=H, overlay=False))
    image = iio.imread(path)
    assert image.shape == (H, W, 3)
    row, col = hand_pixel(model, traj.q[-1], W, H)
    np.testing.assert_allclose(image[row, col], LINK_RGB[1] * 255, atol=3)
    # The ghost at t = 0 shows link 2's hand at the rear bar, faded toward white.
    row0, col0 = hand_pixel(model, traj.q[0], W, H)
    ghost = image[row0, col0].astype(float)
    assert np.all(ghost >= LINK_RGB[1] * 255 - 3) and ghost.min() < 250


def test_gif_by_extension(tmp_path, traj):
    short = swing(T=0.2, n=10)
    info = render.render_trajectory(
        short, tmp_path / "s.gif", render.VideoOptions(width=160, height=120, overlay=False)
    )
    frames = iio.imread(info.path, index=None)
    assert info.fps == 50.0 and frames.shape[:3] == (11, 120, 160)
    assert iio.immeta(info.path, index=0)["duration"] == pytest.approx(20.0)


def test_realistic_style_not_blank(tmp_path):
    short = swing(T=0.1, n=5)
    frames = {}
    render.render_trajectory(
        short,
        tmp_path / "r.mp4",
        render.VideoOptions(style="realistic", width=320, height=240, fps=20),
        on_frame=lambda k, im: frames.setdefault(k, im),
    )
    assert len(frames) == 3
    assert frames[0].std() > 10


def test_recorder_on_a_live_mujoco_loop(tmp_path):
    model = load_model("torque")
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("initial").id)
    recorder = render.FrameRecorder(model, render.VideoOptions(width=320, height=240, fps=50, overlay=False))
    recorder.record(data)
    while data.time < 0.3 - 1e-9:
        data.ctrl[:] = (0.05, -0.05)
        mujoco.mj_step(model, data)
        recorder.record(data)
    assert len(recorder) == 151
    motion = recorder.motion()
    np.testing.assert_allclose(motion.torque[-1], (0.05, -0.05), atol=1e-12)
    raw = {}
    info = recorder.write(tmp_path / "live.mp4", on_frame=lambda k, im: raw.setdefault(k, im))
    assert info.frames == 16 and len(list(iio.imiter(info.path))) == 16
    q_last = np.array(data.qpos)[[0, 2, 1]]  # MuJoCo order to paper order
    row, col = hand_pixel(model, q_last, 320, 240)
    assert nearest_colour(raw[info.frames - 1][row, col]) == ARM2


@pytest.mark.parametrize("error", [RuntimeError, KeyboardInterrupt])
def test_interrupted_render_leaves_no_file(tmp_path, traj, error):
    out = tmp_path / "cut.mp4"

    def stop(k, image):
        if k == 5:
            raise error("stop")

    with pytest.raises(error):
        render.render_trajectory(traj, out, render.VideoOptions(width=160, height=120), on_frame=stop)
    assert list(tmp_path.iterdir()) == []
    # An existing file is left as it was.
    out.write_bytes(b"old")
    with pytest.raises(error):
        render.render_trajectory(traj, out, render.VideoOptions(width=160, height=120), on_frame=stop)
    assert out.read_bytes() == b"old" and list(tmp_path.iterdir()) == [out]


def test_bad_options(tmp_path, traj):
    with pytest.raises(ParameterError, match="1000"):
        render.VideoOptions(fps=1000)
    with pytest.raises(ParameterError, match="2000"):
        render.render_trajectory(traj, tmp_path / "x.mp4", render.VideoOptions(width=2000))
    with pytest.raises(ParameterError, match="even"):
        render.render_trajectory(traj, tmp_path / "x.mp4", render.VideoOptions(width=321))
    with pytest.raises(ParameterError, match=r"\.avi"):
        render.render_trajectory(traj, tmp_path / "x.avi")
    with pytest.raises(ParameterError, match="divide 100"):
        render.render_trajectory(traj, tmp_path / "x.gif", render.VideoOptions(fps=60))
    assert list(tmp_path.iterdir()) == []


DOCUMENTED = "no offscreen OpenGL backend works"
PACKAGES = ("libegl1", "libgl1-mesa-dri", "libosmesa6")


def _run(args, env_gl: str, cwd: Path) -> subprocess.CompletedProcess:
    """Run ``args`` in ``cwd`` with ``MUJOCO_GL=env_gl``, importing this checkout's package."""
    root = str(Path(__file__).resolve().parents[2])
    env = dict(os.environ, MUJOCO_GL=env_gl, PYTHONPATH=root + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.run(args, env=env, cwd=cwd, capture_output=True, text=True, timeout=60)


def test_glcheck_ok_and_missing_backend(tmp_path):
    ok = _run([sys.executable, "-m", "brachiation_mj.cli.glcheck"], "egl", tmp_path)
    assert ok.returncode == 0 and ok.stdout == "" and ok.stderr == ""
    bad = _run([sys.executable, "-m", "brachiation_mj.cli.glcheck"], "nonexistent", tmp_path)
    assert bad.returncode == 1 and bad.stdout == ""
    lines = bad.stderr.strip().splitlines()
    assert len(lines) == 1 and DOCUMENTED in lines[0] and "'nonexistent'" in lines[0]
    assert all(p in lines[0] for p in PACKAGES)


@pytest.mark.parametrize("entry", ["gl-first", "package"])
def test_render_command_missing_backend(tmp_path, traj, entry):
    """``gl-first`` imports brachiation_mj.gl_backend before the CLI; ``package`` is the plain entry
    point, which needs ``brachiation_mj/__init__.py`` to import ``brachiation_mj.gl_backend`` first
    (other commands import mujoco, and mujoco 4 reads MUJOCO_GL on import)."""
    traj.save(tmp_path / "t.npz")
    out = tmp_path / "v.mp4"
    argv = ["render", "--trajectory", str(tmp_path / "t.npz"), "--out", str(out)]
    code = f"import sys, brachiation_mj.gl_backend; from brachiation_mj.cli.main import main; sys.exit(main({argv!r}))"
    args = (
        [sys.executable, "-c", code]
        if entry == "gl-first"
        else [sys.executable, "-m", "brachiation_mj.cli.main", *argv]
    )
    bad = _run(args, "nonexistent", tmp_path)
    assert bad.returncode == 2, bad.stderr
    assert DOCUMENTED in bad.stderr and all(p in bad.stderr for p in PACKAGES)
    assert "Traceback" not in bad.stderr and not out.exists()


def test_slow_motion_frames_name_and_overlay(tmp_path, traj):
    """4x slow motion: four times the frames of the same swing, the factor in the file name
    and drawn in the overlay (the overlay pixels differ from the real-time frame's only there)."""
    assert render.slowmo_name(tmp_path / "swing_stick.mp4", 4.0) == tmp_path / "swing_stick_4x.mp4"
    assert render.slowmo_name(tmp_path / "a.gif", 2.5).name == "a_2.5x.gif"
    assert render.slowmo_name(tmp_path / "a.mp4", 1.0).name == "a.mp4"
    assert render.playback_label(4.0) == "4x slow motion" and render.playback_label(1) == "real time"
    first = {}
    infos = {}
    for factor in (1.0, 4.0):
        options = render.VideoOptions(width=320, height=240, fps=FPS, slowmo=factor)
        infos[factor] = render.render_trajectory(
            traj,
            render.slowmo_name(tmp_path / "s.mp4", factor),
            options,
            on_frame=lambda k, im, f=factor: first.setdefault(f, im) if k == 0 else None,
        )
    assert infos[1.0].frames == 22 and infos[4.0].frames == 85  # round(0.7 * 4 * 30) + 1
    assert infos[4.0].duration == pytest.approx(85 / FPS) and infos[4.0].motion_time == traj.T
    assert len(list(iio.imiter(tmp_path / "s_4x.mp4"))) == 85
    differ = np.any(first[1.0] != first[4.0], axis=-1)
    rows, cols = np.nonzero(differ)
    assert rows.size > 20  # the label "real time" vs "4x slow motion" is drawn
    # only one text line of the bottom-left overlay (the playback line), in its value column
    assert rows.min() > 240 / 2 and rows.max() - rows.min() < 16 and cols.max() < 320 * 0.85


def test_realistic_visual_geoms_add_no_mass_and_collide_with_nothing():
    """The prototype's drawn parts (plates, tube, motors, gearheads, J hooks) are visual
    only: removing them changes no mass, COM or inertia, no contact, and no step of the
    simulation (bit for bit)."""
    from brachiation_mj.mjcf.loader import make_spec

    def robot_visuals(spec):
        return [g for b in ("arm1", "joint_lump", "torso", "arm2") for g in spec.body(b).geoms if g.group == 2]

    spec = make_spec("dcmotor")
    visual = robot_visuals(spec)
    names = {g.name for g in visual}
    assert {
        "shoulder1_motor_visual",
        "shoulder2_motor_visual",
        "shoulder1_gearhead_visual",
        "shoulder2_gearhead_visual",
        "arm1_visual",
        "arm2_visual",
        "torso_visual",
        "hook1_visual_shank",
        "hook2_visual_6",
    } <= names
    for g in visual:
        assert g.contype == 0 and g.conaffinity == 0 and g.density == 0, g.name
    full = spec.compile()
    bare_spec = make_spec("dcmotor")
    for g in robot_visuals(bare_spec):
        bare_spec.delete(g)
    bare = bare_spec.compile()
    assert full.ngeom - bare.ngeom == len(visual) == 28  # 10 per arm, 5 at the shoulder, 3 body
    for field in ("body_mass", "body_ipos", "body_iquat", "body_inertia", "body_subtreemass"):
        np.testing.assert_array_equal(getattr(full, field), getattr(bare, field), err_msg=field)
    # The motors' housings are drawn to scale: 28 mm and 22 mm diameters, 52 + 32 mm long.
    assert full.geom("shoulder1_motor_visual").size[:2] == pytest.approx((0.014, 0.026))
    assert full.geom("shoulder2_gearhead_visual").size[:2] == pytest.approx((0.011, 0.016))
    # A swing that hits the target bar: the same contacts and states with or without them.
    runs = []
    for m in (full, bare):
        d = mujoco.MjData(m)
        mujoco.mj_resetDataKeyframe(m, d, m.key("initial").id)
        contacts = 0
        for k in range(400):
            d.ctrl[:] = (12.0 * np.sin(9 * d.time), -10.0)
            mujoco.mj_step(m, d)
            contacts += d.ncon
            for c in d.contact[: d.ncon]:
                assert m.geom_group[c.geom1] != 2 and m.geom_group[c.geom2] != 2
        runs.append((np.array(d.qpos), np.array(d.qvel), contacts))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    np.testing.assert_array_equal(runs[0][1], runs[1][1])
    assert runs[0][2] == runs[1][2] > 0  # some contact happened, identically
