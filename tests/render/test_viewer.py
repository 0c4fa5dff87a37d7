"""`brachiation-mj view`: one-line errors without a display, policies by name or file, and
the dm_control viewer drawing the robot in a real X server (Xvfb)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

from brachiation_mj.errors import ParameterError
from brachiation_mj.render import viewer

REPO = Path(__file__).resolve().parents[2]
WIDTH, HEIGHT = 640, 480


def _cli_env(**changes) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["PYTHONPATH"] = str(REPO)
    env.update(changes)
    return env


def _view(args, env, **kwargs):
    return subprocess.Popen(
        [sys.executable, "-m", "brachiation_mj.cli", "view", *args],
        env=env,
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kwargs,
    )


@pytest.mark.parametrize("display", [None, ":187"])
def test_no_display_is_one_clear_line(display):
    env = _cli_env() if display is None else _cli_env(DISPLAY=display)
    proc = _view(["--policy", "zero"], env)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("brachiation-mj view: error: the viewer needs a display")
    reason = "neither DISPLAY nor WAYLAND_DISPLAY" if display is None else f"display '{display}'"
    assert reason in lines[0] and "Xvfb" in lines[0]
    assert "Traceback" not in err and out == ""


def test_policy_factory_by_name_and_file(tmp_path):
    from brachiation_mj.suite import load

    env = load("brachiation", "swing_grasp_exact")
    zero = viewer.policy_factory("zero")(env)
    np.testing.assert_array_equal(zero(env.reset()), [0.0, 0.0])
    script = tmp_path / "mine.py"
    script.write_text(
        "import numpy as np\n\ndef make_policy(env):\n    return lambda ts: np.full(env.action_spec().shape, 0.25)\n"
    )
    mine = viewer.policy_factory(str(script))(env)
    np.testing.assert_array_equal(mine(env.reset()), [0.25, 0.25])
    (tmp_path / "bad.py").write_text("x = 1\n")
    with pytest.raises(ParameterError, match="make_policy"):
        viewer.policy_factory(str(tmp_path / "bad.py"))
    with pytest.raises(ParameterError, match="unknown policy 'random'"):
        viewer.policy_factory("random")
    with pytest.raises(ParameterError, match="not found"):
        viewer.policy_factory(str(tmp_path / "missing.npz"))
    with pytest.raises(ParameterError, match="not --policy zero"):
        viewer.policy_factory("zero", trajectory="x.npz")


def test_session_restarts_draw_new_seeded_episodes():
    def start(session) -> np.ndarray:
        env = session.load()  # what the viewer calls on its start and on every Backspace
        env.reset()
        return np.array(env.physics.data.qpos)

    sessions = [viewer.Session("swing_grasp", viewer.policy_factory("zero"), seed=3) for _ in range(2)]
    starts = [[start(s) for _ in range(2)] for s in sessions]
    np.testing.assert_array_equal(starts[0][0], starts[1][0])  # same seed: same episodes
    np.testing.assert_array_equal(starts[0][1], starts[1][1])
    assert np.abs(starts[0][0] - starts[0][1]).max() > 1e-4  # a restart: the next perturbation


# ---------------------------------------------------------------------------- under Xvfb


@pytest.fixture(scope="module")
def xvfb():
    if shutil.which("Xvfb") is None or shutil.which("xwd") is None or shutil.which("xdotool") is None:
        pytest.skip("Xvfb, xwd or xdotool not installed (apt-get install xvfb x11-apps xdotool)")
    read, write = os.pipe()
    server = subprocess.Popen(
        ["Xvfb", "-displayfd", str(write), "-screen", "0", "1024x768x24", "-nolisten", "tcp"],
        pass_fds=(write,),
        stderr=subprocess.DEVNULL,
    )
    os.close(write)
    with os.fdopen(read) as fh:
        number = fh.readline().strip()  # Xvfb picks a free display and writes its number
    if not number:
        server.kill()
        pytest.skip("Xvfb could not start a display")
    yield f":{number}"
    server.terminate()
    server.wait(timeout=10)


def _window(display: str, proc, timeout: float = 180.0) -> str:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise AssertionError(f"view exited early: {proc.stderr.read()}")
        found = subprocess.run(
            ["xdotool", "search", "--name", "brachiation/"], capture_output=True, text=True, env={"DISPLAY": display}
        )
        if found.stdout.strip():
            return found.stdout.split()[0]
        time.sleep(0.5)
    raise AssertionError("no viewer window appeared")


def _xwd_rgb(raw: bytes) -> np.ndarray:
    """An xwd dump (X11's XWDFileHeader, then the colormap, then the pixels) of a TrueColor
    window with 32 bits a pixel, as (height, width, 3) uint8 RGB."""
    header = np.frombuffer(raw[:100], dtype=">u4")
    header_size, version, width, height = (int(header[i]) for i in (0, 1, 4, 5))
    byte_order, bpp, bytes_per_line, ncolors = (int(header[i]) for i in (7, 11, 12, 19))
    assert version == 7 and bpp == 32, f"xwd dump version {version}, {bpp} bits a pixel: expected 7 and 32"
    start = header_size + 12 * ncolors  # each XWDColor is 12 bytes
    rows = np.frombuffer(raw[start : start + height * bytes_per_line], dtype="<u4" if byte_order == 0 else ">u4")
    pixels = rows.reshape(height, bytes_per_line // 4)[:, :width]
    channels = []
    for mask in (int(header[14]), int(header[15]), int(header[16])):  # red, green, blue masks
        shift = (mask & -mask).bit_length() - 1
        channels.append((pixels & mask) >> shift)
    return np.stack(channels, axis=-1).astype(np.uint8)


def _shot(display: str, window: str, path: Path) -> np.ndarray:
    shot = subprocess.run(["xwd", "-id", window, "-silent"], capture_output=True, env={"DISPLAY": display})
    assert shot.returncode == 0, shot.stderr.decode(errors="replace")
    image = _xwd_rgb(shot.stdout)
    iio.imwrite(path, image)  # kept beside the test's other files for a look
    return image.reshape(HEIGHT, WIDTH, 3).astype(int)


def _first_frame(display: str, window: str, path: Path, timeout: float = 120.0) -> np.ndarray:
    """The first screenshot with the scene drawn (the window is black until the first frame
    arrives: software GL on a shared CPU), then one more second for it to settle."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            image = _shot(display, window, path)
        except AssertionError:  # BadMatch: the window exists but is not mapped yet
            time.sleep(0.5)
            continue
        if (image.max(axis=-1) > 30).mean() > 0.5:
            time.sleep(1.0)
            return _shot(display, window, path)
        time.sleep(0.5)
    raise AssertionError("the viewer drew nothing")


def _regions(image: np.ndarray) -> dict[str, np.ndarray]:
    """Pixels (row, col) of each link's lit colour: blue link 1, red link 2, green link 3."""
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    masks = {
        "link1": (b - r > 80) & (b - g > 30),
        "link2": (r - g > 80) & (r - b > 80),
        "link3": (g - r > 60) & (g - b > 50),
    }
    return {k: np.argwhere(m) for k, m in masks.items()}


def test_viewer_shows_the_robot_and_pauses(xvfb, tmp_path):
    sys.path.insert(0, str(REPO / "tests"))
    from tests.render.test_video import swing

    swing().save(tmp_path / "swing.npz")
    env = _cli_env(DISPLAY=xvfb)
    proc = _view(
        ["--task", "swing_grasp_exact", "--policy", str(tmp_path / "swing.npz"), "--size", f"{WIDTH}x{HEIGHT}"], env
    )
    try:
        window = _window(xvfb, proc)
        paused = _first_frame(xvfb, window, tmp_path / "paused.png")
        assert paused.shape[:2] == (HEIGHT, WIDTH)
        regions = _regions(paused)
        for name, pixels in regions.items():
            assert len(pixels) > 300, (name, len(pixels))
        centre = {k: v.mean(axis=0) for k, v in regions.items()}  # (row, col)
        # The initial posture seen from the side: link 2 (red) reaches up-left to the rear
        # bar, link 1 (blue) up-right to the pivot bar, the body (green) hangs below both.
        assert centre["link2"][1] < centre["link1"][1] - 40
        assert centre["link3"][0] > max(centre["link1"][0], centre["link2"][0]) + 40
        # They meet at the shoulder: link 1's and link 2's lowest pixels and the body's top.
        ends = np.array(
            [
                regions["link1"][regions["link1"][:, 0].argmax()],
                regions["link2"][regions["link2"][:, 0].argmax()],
                regions["link3"][regions["link3"][:, 0].argmin()],
            ]
        )
        assert np.ptp(ends, axis=0).max() < 0.1 * HEIGHT, ends
        # Still paused (dm_control's viewer starts paused): the same picture a second later.
        time.sleep(1.0)
        again = _regions(_shot(xvfb, window, tmp_path / "paused2.png"))["link2"]
        assert abs(len(again) - len(regions["link2"])) < 0.02 * len(regions["link2"])
        # Space resumes: the reference policy swings link 2 toward the target bar.
        subprocess.run(["xdotool", "key", "--window", window, "space"], check=True, env={"DISPLAY": xvfb})
        moved = None
        for _ in range(20):
            time.sleep(1.0)
            red = _regions(_shot(xvfb, window, tmp_path / "running.png"))["link2"]
            if len(red) and red.mean(axis=0)[1] > centre["link2"][1] + 60:
                moved = red.mean(axis=0)
                break
        assert moved is not None, "link 2 did not swing after Space"
    finally:
        proc.kill()
        proc.wait(timeout=10)


# ---------------------------------------------------------------------------- the ladder tasks


def test_ladder_reference_policy_is_the_gait(gait_plans):
    """On the ladder task the reference policy is the gait's tracking: the same swings, caught at
    the same instants as run_gait (4 bars, seed 2); a trajectory is refused there."""
    from brachiation_mj.sim import gait
    from brachiation_mj.sim import traversal as tv
    from brachiation_mj.suite import load

    env = load("brachiation", "ladder", task_kwargs={"random": 2, "bars": 4})
    policy = viewer.policy_factory("reference", task="ladder")(env)
    ts = env.reset()
    while not ts.last():
        ts = env.step(policy(ts))
    out = env.task.outcome
    assert out.status == tv.REACHED_END and out.bars_reached == 2
    ref = gait.run_gait(4, seed=2).outcome
    for a, b in zip(out.swings, ref.swings, strict=True):
        assert (a.hand, a.from_bar, a.to_bar) == (b.hand, b.from_bar, b.to_bar)
        assert a.grasp_time_s == pytest.approx(b.grasp_time_s, abs=1e-9)
    with pytest.raises(ParameterError, match="trajectory is for the swing tasks"):
        viewer.policy_factory("reference", trajectory="x.npz", task="ladder")
    with pytest.raises(ParameterError, match="trajectory is for the swing tasks"):
        viewer.policy_factory("swing.npz", task="ladder_irregular")
    zero = viewer.policy_factory("zero", task="ladder")(env)
    np.testing.assert_array_equal(zero(env.reset()), [0.0, 0.0])


def test_ladder_reference_policy_turns_the_body_for_a_tilted_swing(gait_plans, monkeypatch):
    """Where the gait plans a swing with the body tilted (here hand 1's, its hanging start
    refused by a stub), the task's reference policy turns the body in the task's 0.1 s dwell
    (hold.BodyTurn in the dwell as it is) and the tilted swing catches the last bar (4 bars,
    seed 2). The fixed dwell is a third of the gait's turn: the body starts the swing 39 mrad
    short of the 0.2 rad tilt (measured; the gait's 0.3 s turn ends 0.5 mrad off)."""
    from brachiation_mj.mjcf import free
    from brachiation_mj.mjcf.conventions import to_paper
    from brachiation_mj.sim import swing_plans
    from brachiation_mj.sim import traversal as tv
    from brachiation_mj.suite import load

    real = swing_plans.plan_swing

    def plan(hand, spacing=None, height=0.0, **kw):
        if hand == 1 and kw.get("tilt", (0.0, 0.0))[0] == 0.0 and spacing is not None:
            raise swing_plans.NoFeasibleSwing("stubbed: no swing from the hanging posture")
        return real(hand, spacing, height, **kw)

    monkeypatch.setattr(swing_plans, "plan_swing", plan)
    env = load("brachiation", "ladder", task_kwargs={"random": 2, "bars": 4})
    policy = viewer.policy_factory("reference", task="ladder")(env)
    ts, phi = env.reset(), None
    while not ts.last():
        ts = env.step(policy(ts))
        trav = env.task.traversal
        if phi is None and trav.phase == tv.SWING and trav.swing.record.index == 1:
            q = to_paper(env.physics.data.qpos[list(free.HINGE_DOFS)])
            phi = float((q[0] + q[2] + np.pi) % (2 * np.pi) - np.pi)
    out = env.task.outcome
    assert out.status == tv.REACHED_END and out.bars_reached == 2
    # the body turned toward the tilt, short of it by the dwell (measured -0.1610 rad)
    assert phi == pytest.approx(-0.2 + 0.039, abs=0.003)


def test_viewer_follows_the_robot_along_the_ladder(xvfb, tmp_path):
    """`view --task ladder`: the robot drawn in the middle of the window (the camera tracks it
    from the side), still while paused; after Space the gait's policy brachiates, the robot
    stays in view and its pose changes."""
    env = _cli_env(DISPLAY=xvfb)
    proc = _view(["--task", "ladder", "--size", f"{WIDTH}x{HEIGHT}"], env)
    try:
        window = _window(xvfb, proc)
        paused = _first_frame(xvfb, window, tmp_path / "paused.png")
        regions = _regions(paused)
        for name, pixels in regions.items():
            assert len(pixels) > 300, (name, len(pixels))
        robot = np.vstack(list(regions.values()))
        assert WIDTH / 4 < robot[:, 1].mean() < 3 * WIDTH / 4, robot.mean(axis=0)
        # the start as the swing task's: link 2 up-left to bar 0, link 1 up-right to bar 1
        assert regions["link2"].mean(axis=0)[1] < regions["link1"].mean(axis=0)[1] - 30
        time.sleep(1.0)
        again = _regions(_shot(xvfb, window, tmp_path / "paused2.png"))["link2"]
        assert abs(len(again) - len(regions["link2"])) < 0.02 * len(regions["link2"])
        subprocess.run(["xdotool", "key", "--window", window, "space"], check=True, env={"DISPLAY": xvfb})
        # Screenshots back to back (each takes 0.1-0.3 s): link 2 is ahead of link 1 for about
        # 0.9 s of each 1.46 s cycle of two swings, and behind it again once the 20 swings end,
        # so shots a second apart could alias with the cycle and miss every forward phase.
        moved, columns, deadline = None, [], time.monotonic() + 40.0
        while moved is None and time.monotonic() < deadline:
            time.sleep(0.1)
            now = _regions(_shot(xvfb, window, tmp_path / "running.png"))
            red = now["link2"]
            columns.append(round(float(red.mean(axis=0)[1])) if len(red) else None)
            if len(red) > 100 and red.mean(axis=0)[1] > regions["link2"].mean(axis=0)[1] + 60:
                moved = now
        if moved is None:
            proc.kill()
            raise AssertionError(
                f"link 2 did not swing after Space: its columns {columns} against "
                f"{regions['link2'].mean(axis=0)[1]:.0f} paused; the viewer's "
                f"stderr: {proc.communicate(timeout=10)[1][-3000:]}"
            )
        robot = np.vstack([v for v in moved.values() if len(v)])
        assert WIDTH / 4 < robot[:, 1].mean() < 3 * WIDTH / 4  # still followed
    finally:
        proc.kill()
        proc.wait(timeout=10)
