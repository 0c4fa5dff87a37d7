"""The ladder video: the stick style following the robot along a whole traversal.

:class:`LadderRecorder` is a ``frame_callback`` for :func:`brachiation_mj.sim.gait.run_gait`
(``recorder(model, data, traversal)`` after every physics step): it stores the state (time,
qpos, joint torques, armature voltages) and the traversal's bookkeeping (swing index, its hand
and bars, phase) of the *first* traversal it sees, so ``evaluate_gait`` with several episodes
records the first one. :func:`record_gait` runs the gait with one. :func:`render_ladder` renders
a :class:`LadderRecording` to MP4 or GIF (atomically, as every video of :mod:`brachiation_mj.render`).

What a frame shows (the stick style of :mod:`brachiation_mj.render.scene`):

- the orthographic ``side`` camera moved along x only, centred on the shoulder's x smoothed by
  a zero-phase Gaussian (:data:`CAMERA_SMOOTHING_S`; the motion is known in advance, so the
  average looks both ways and a steady advance is followed without lag); the bars stay fixed in
  the world and pass through the frame;
- every bar a circle, its index 0 .. n-1 written above it;
- ghosts of the poses of the last :data:`GHOST_WINDOW_S` every 0.05 s, fading to nothing with
  age; the trail of the current swing's hand tip (hook1_tip or hook2_tip) since it let go;
- the overlay: time, playback speed, swing k of N with its hand and bars (or the dwell), U2 and
  U3 (N m at the joints) and both armature voltages (V).

Frame rule as :func:`~brachiation_mj.render.video.frame_times`: a traversal of T s at
``slowmo`` and ``fps`` has round(T slowmo fps) + 1 frames. Default 960x540 at 30 fps in 2x
slow motion: a 20-swing traversal (14.4 s) is 864 frames.
"""

from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from brachiation_mj.atomic import atomic_path, check_output
from brachiation_mj.checks import Progress, check_number
from brachiation_mj.errors import ParameterError, StateError
from brachiation_mj.render.motion import PoseSampler, joint_torques
from brachiation_mj.render.offscreen import Offscreen, check_size
from brachiation_mj.render.scene import (
    BAR_RGB,
    SITES,
    StickPainter,
    StickStyle,
    set_flags,
    stick_option,
)
from brachiation_mj.render.video import (
    STICK_TESSELLATION,
    FrameCallback,
    VideoInfo,
    VideoOptions,
    encode_frames,
    frame_times,
    output_suffix,
    playback_label,
)
from brachiation_mj.sim.traversal import PHASES

#: Default frame rates: MP4 30 fps (the ladder moves slower on screen than one swing does), GIF
#: 25 fps (a GIF's fps must divide 100).
DEFAULT_FPS = {".mp4": 30.0, ".gif": 25.0}
#: Default playback: 2x slow motion.
DEFAULT_SLOWMO = 2.0
#: Standard deviation (s of motion) of the Gaussian that smooths the shoulder's x for the camera.
CAMERA_SMOOTHING_S = 0.4
#: Ghosts older than this (s of motion) are not drawn; they fade linearly to nothing over it.
GHOST_WINDOW_S = 0.6
#: The bar numbers sit this far (m) above each bar's axis.
LABEL_HEIGHT_M = 0.05
LABEL_RGB = np.array([0.30, 0.30, 0.32])
CAMERA = "side"


@dataclass(frozen=True)
class LadderVideoOptions:
    """How to render a traversal. ``fps`` None: 30 for MP4, 25 for GIF."""

    width: int = 960
    height: int = 540
    fps: float | None = None
    slowmo: float = DEFAULT_SLOWMO
    overlay: bool = True
    bar_numbers: bool = True
    camera_smoothing_s: float = CAMERA_SMOOTHING_S
    ghost_window_s: float = GHOST_WINDOW_S
    stick: StickStyle = field(default_factory=StickStyle)

    def __post_init__(self) -> None:
        # the swing videos' rules for fps and slow motion, stated once there
        VideoOptions(width=self.width, height=self.height, fps=self.fps, slowmo=self.slowmo)
        for name in ("width", "height"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
                raise ParameterError(f"video {name} must be an integer number of pixels, got {v!r}")
        check_number("camera_smoothing_s", self.camera_smoothing_s, low=0.0)
        check_number("ghost_window_s", self.ghost_window_s, low=0.0)

    def fps_for(self, suffix: str) -> float:
        """The frame rate (frames/s) of a video with file ``suffix``: ``fps`` or the format's default,
        checked as :meth:`~brachiation_mj.render.video.VideoOptions.fps_for` checks it."""
        return VideoOptions(fps=DEFAULT_FPS[suffix] if self.fps is None else self.fps).fps_for(suffix)


class LadderRecording:
    """A recorded traversal: per physics step the time (s), qpos, joint torques (U2, U3; N m),
    voltages (ctrl order; V), the current swing's index, hand, from and to bar, and the phase;
    the bars' (x, z) (m) and the model to draw with."""

    def __init__(self, model: mujoco.MjModel, n_bars: int, bars_xz: np.ndarray):
        self.model = model
        self.n_bars = int(n_bars)
        self.bars_xz = np.array(bars_xz, dtype=float)
        self.status = "running"
        self._rows: list[tuple] = []
        self._arrays: dict[str, np.ndarray] | None = None

    def __len__(self) -> int:
        return len(self._rows)

    @property
    def n_swings(self) -> int:
        """Swings of the whole ladder (n_bars - 2)."""
        return self.n_bars - 2

    def append(self, t, qpos, torque, volts, bookkeeping: tuple[int, int, int, int, int]) -> None:
        """One physics step: time (s), qpos, torques (N m), voltages (V) and the traversal's
        (swing index, hand, from bar, to bar, phase index of ``PHASES``)."""
        self._rows.append((t, qpos, torque, volts, *bookkeeping))
        self._arrays = None

    def arrays(self) -> dict[str, np.ndarray]:
        """The recording as arrays: t (K,), qpos (K, nq), torque (K, 2), volts (K, 2), swing,
        hand, from_bar, to_bar, phase (K,) ints (phase indexes ``swing``, ``dwell``, ``done``)."""
        if not self._rows:
            raise StateError("nothing recorded: pass the recorder as run_gait(frame_callback=...)")
        if self._arrays is None:
            cols = list(zip(*self._rows))
            names = ("t", "qpos", "torque", "volts", "swing", "hand", "from_bar", "to_bar", "phase")
            self._arrays = {n: np.array(c, dtype=float if k < 4 else int) for k, (n, c) in enumerate(zip(names, cols))}
        return self._arrays

    @property
    def duration(self) -> float:
        """s of motion recorded (first to last step)."""
        t = self.arrays()["t"]
        return float(t[-1] - t[0])


class LadderRecorder:
    """``run_gait(frame_callback=LadderRecorder())``: records the first traversal it is called
    with (see the module docstring); :attr:`recording` holds it."""

    def __init__(self):
        self.recording: LadderRecording | None = None
        self._trav = None

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData, traversal) -> None:
        if self._trav is None:
            self._trav = traversal
            # a copy: the run writes the model (the hands' contact bits); drawing needs kinematics
            self.recording = LadderRecording(copy.deepcopy(model), traversal.n_bars, traversal.bars_xz)
        elif traversal is not self._trav:
            return  # a later episode
        rec = self.recording
        assert rec is not None  # made on the first call
        sw = traversal.swing
        r = sw.record if sw is not None else None
        phase = PHASES.index(traversal.phase)
        rec.append(
            float(data.time),
            np.array(data.qpos),
            joint_torques(model, data),
            np.array(data.ctrl[:2]),
            (
                -1 if r is None else r.index,
                0 if r is None else r.hand,
                -1 if r is None else r.from_bar,
                -1 if r is None else r.to_bar,
                phase,
            ),
        )
        rec.status = traversal.status


def record_gait(bars: int = 22, **kwargs):
    """:func:`~brachiation_mj.sim.gait.run_gait` (``kwargs`` as there) with a recorder:
    returns (GaitResult, LadderRecording)."""
    from brachiation_mj.sim import gait

    recorder = LadderRecorder()
    result = gait.run_gait(bars, frame_callback=recorder, **kwargs)
    if recorder.recording is None:
        raise StateError(f"the traversal took no step ({result.outcome.status}: {result.outcome.message})")
    return result, recorder.recording


def smooth(x: np.ndarray, dt: float, sigma_s: float) -> np.ndarray:
    """Zero-phase Gaussian smoothing of samples ``x`` every ``dt`` s (edges held)."""
    if sigma_s <= 0 or x.size < 2:
        return x.copy()
    half = int(math.ceil(3.0 * sigma_s / dt))
    k = np.exp(-0.5 * (np.arange(-half, half + 1) * dt / sigma_s) ** 2)
    k /= k.sum()
    padded = np.concatenate([np.full(half, x[0]), x, np.full(half, x[-1])])
    return np.convolve(padded, k, mode="valid")


class LadderFrames:
    """Renders the frame of any time of a recording (rows bottom-up, colours inverted as the
    stick style's: see :meth:`image`)."""

    inverted = True

    def __init__(self, rec: LadderRecording, options: LadderVideoOptions, screen: Offscreen | None):
        a = rec.arrays()
        self.rec, self.options, self.screen = rec, options, screen
        self.model = rec.model
        self.data = mujoco.MjData(self.model)
        self.t = a["t"] - a["t"][0]
        self.t0 = float(a["t"][0])
        self.a = a
        self.option = stick_option()
        self.painter = StickPainter(self.model, options.stick, inverted=True)
        self._all_bars = list(self.painter.bars)  # (centre, radius); only the visible are drawn
        self.points = PoseSampler(self.model).points(a["qpos"])  # (K, 4, 2)
        dt = float(np.median(np.diff(self.t))) if self.t.size > 1 else 1.0
        self.camera_x = smooth(self.points[:, 1, 0], dt, options.camera_smoothing_s)
        self._cam = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, CAMERA)
        if self._cam < 0:
            raise ParameterError(f"the model has no camera named {CAMERA!r}")
        mujoco.mj_forward(self.model, self.data)
        self.camera_z = float(self.data.cam_xpos[self._cam, 2])
        self.extent = float(self.model.cam_fovy[self._cam])  # orthographic: visible height (m)
        interval = options.stick.ghost_interval
        self.ghost_idx = (
            np.searchsorted(self.t, np.arange(0.0, self.t[-1] + 1e-9, interval))
            if interval > 0 and options.ghost_window_s > 0
            else np.zeros(0, int)
        )
        self.ghost_idx = np.minimum(self.ghost_idx, self.t.size - 1)
        self._starts: dict[int, int] = {}
        for k, s in enumerate(a["swing"]):
            self._starts.setdefault(int(s), k)
        self._hand_site = {1: SITES.index("hook1_tip"), 2: SITES.index("hook2_tip")}

    # -- geometry -----------------------------------------------------------------------
    def index(self, t: float) -> int:
        """The last recorded step at or before ``t`` (s from the first)."""
        return min(max(int(np.searchsorted(self.t, t + 1e-12, side="right")) - 1, 0), self.t.size - 1)

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, float]:
        """(points (4, 2), qpos, camera x) at ``t`` (linear between steps)."""
        k = self.index(t)
        if k + 1 < self.t.size and t > self.t[k]:
            w = (t - self.t[k]) / (self.t[k + 1] - self.t[k])
            lerp = lambda v: (1 - w) * v[k] + w * v[k + 1]  # noqa: E731
            return lerp(self.points), lerp(self.a["qpos"]), float(lerp(self.camera_x))
        return self.points[k], self.a["qpos"][k], float(self.camera_x[k])

    def to_pixel(self, xz, camera_x: float) -> tuple[float, float]:
        """(column, row from the top) of world (x, z) in a frame whose camera sits at x."""
        scale = self.options.height / self.extent
        col = self.options.width / 2 + (xz[0] - camera_x) * scale
        row = self.options.height / 2 - (xz[1] - self.camera_z) * scale
        return col, row

    def visible_bars(self, camera_x: float) -> list[int]:
        """The indices of the bars within the frame's width when the camera sits at ``camera_x`` (m)."""
        half = 0.5 * self.options.width * self.extent / self.options.height
        return [i for i, (x, _) in enumerate(self.rec.bars_xz) if abs(x - camera_x) <= half]

    # -- text ------------------------------------------------------------------------------
    def overlay(self, t: float, k: int) -> tuple[str, str]:
        """The overlay's two columns (names, values) at time ``t`` (s) and recorded step ``k``: the
        time, the playback speed, the swing and hand or the end status, and each motor's torque
        (N m) and voltage (V)."""
        a, n = self.a, self.rec.n_swings
        left = ["time", "playback"]
        right = [f"{t + self.t0:.3f} s", playback_label(self.options.slowmo)]
        swing, hand, phase = int(a["swing"][k]), int(a["hand"][k]), PHASES[int(a["phase"][k])]
        bars = f"bar {a['from_bar'][k]} -> {a['to_bar'][k]}"
        if phase == "swing":
            left += ["swing", "hand"]
            right += [f"{swing + 1} of {n}", f"{hand} swinging, {bars}"]
        elif phase == "dwell":
            left += ["swing", "hand"]
            right += [f"{swing + 1} of {n} caught", "both hold (dwell)"]
        else:
            left += ["swing", "end"]
            right += [f"{swing + 1} of {n}", self.rec.status.replace("_", " ")]
        for name, u, v in zip(("U2", "U3"), a["torque"][k], a["volts"][k]):
            left.append(name)
            right.append(f"{u:+.3f} N m  {v:+5.1f} V")
        return "\n".join(left), "\n".join(right)

    def labels(self, camera_x: float) -> list[tuple[str, float, float, np.ndarray]]:
        """The bar numbers to draw for a camera at ``camera_x`` (m): (text, x, y, rgb) per visible
        bar, x and y relative to the frame from its bottom left (``mjr_text``), colours inverted."""
        out = []
        rgb = 1.0 - LABEL_RGB  # painted inverted, as everything of the stick style
        for i in self.visible_bars(camera_x):
            x, z = self.rec.bars_xz[i]
            col, row = self.to_pixel((x, z + LABEL_HEIGHT_M), camera_x)
            # mjr_text: relative coordinates from the bottom left; the text starts there
            text = str(i)
            dx = 0.25 * len(text) * self.screen.char_width_px() if self.screen else 0.0
            out.append((text, (col - dx) / self.options.width, 1.0 - row / self.options.height, rgb))
        return out

    # -- frames --------------------------------------------------------------------------
    def image(self, buf: np.ndarray) -> np.ndarray:
        """A rendered buffer as a top-down RGB image in true colours (a new array)."""
        return 255 - buf[::-1]

    def decorate(self, scene, t: float, k: int, points: np.ndarray, camera_x: float) -> None:
        """Paint the stick diagram into ``scene`` for time ``t`` (s), recorded step ``k``, the pose
        ``points`` (4, 2) and a camera at ``camera_x`` (m): the visible bars, the fading ghosts of
        the last :attr:`LadderVideoOptions.ghost_window_s`, and the swinging hand's trail."""
        half = 0.5 * self.options.width * self.extent / self.options.height
        self.painter.bars = [(c, r) for c, r in self._all_bars if abs(c[0] - camera_x) <= half + r]
        window = self.options.ghost_window_s
        ghosts = []
        for g in self.ghost_idx[(self.t[self.ghost_idx] <= t + 1e-9) & (self.t[self.ghost_idx] > t - window)]:
            strength = 0.8 * (1.0 - (t - self.t[g]) / window) if window > 0 else 0.0
            if strength > 0.02:
                ghosts.append((self.points[g], strength))
        trail = np.zeros((0, 2))
        swing, hand = int(self.a["swing"][k]), int(self.a["hand"][k])
        if swing >= 0 and hand in self._hand_site:
            start = self._starts[swing]
            site = self._hand_site[hand]
            trail = np.concatenate([self.points[start : k + 1 : 3, site], points[site][None]])
        line_px = max(1.0, 2.0 * self.options.height / 720)
        self.painter.paint(scene, points, ghosts, trail, line_px)

    def render(self, t: float, out: np.ndarray) -> np.ndarray:
        """Render the frame at time ``t`` (s from the first step) into the screen buffer ``out``
        (rows bottom-up, colours inverted) and return it; StateError without an offscreen context."""
        screen = self.screen
        if screen is None:
            raise StateError("these frames were made without an offscreen context: nothing to render into")
        points, qpos, cx = self.sample(t)
        k = self.index(t)
        self.data.qpos[:] = qpos
        mujoco.mj_forward(self.model, self.data)
        self.data.cam_xpos[self._cam, 0] = cx  # the side camera, moved along x only
        screen.update(self.data, CAMERA, self.option)
        set_flags(screen.scene, "stick", False)
        self.decorate(screen.scene, t, k, points, cx)
        overlay = self.overlay(t, k) if self.options.overlay else None
        texts = self.labels(cx) if self.options.bar_numbers else None
        return screen.render(out, overlay, texts)


def check_video(path: str | Path, options: LadderVideoOptions) -> Path:
    """What can be checked of a ladder video before the traversal runs: the format by the
    name's extension, its fps, an even size for MP4, at least 16 px. ParameterError names it."""
    path = check_output(path, name="video")
    suffix = output_suffix(path)
    options.fps_for(suffix)
    for name in ("width", "height"):
        if getattr(options, name) < 16:
            raise ParameterError(f"video {name} must be >= 16 px, got {getattr(options, name)}")
    if suffix == ".mp4" and (options.width % 2 or options.height % 2):
        raise ParameterError(f"an MP4 (yuv420p) needs an even width and height, got {options.width}x{options.height}")
    return path


def _check_recording(rec) -> LadderRecording:
    if not isinstance(rec, LadderRecording):
        raise ParameterError(f"expected a LadderRecording (LadderRecorder().recording), got {type(rec).__name__}")
    rec.arrays()
    return rec


def render_ladder(
    rec: LadderRecording,
    path: str | Path,
    options: LadderVideoOptions = LadderVideoOptions(),
    *,
    progress: Progress | None = None,
    on_frame: FrameCallback | None = None,
) -> VideoInfo:
    """Render a recorded traversal to ``path`` (.mp4 or .gif by extension), atomically.
    ``progress(done, total, "frames")`` after each frame; ``on_frame(k, image)`` gets each
    frame as a top-down RGB image."""
    rec = _check_recording(rec)
    path = check_video(path, options)
    suffix = path.suffix.lower()
    fps = options.fps_for(suffix)
    check_size(rec.model, options.width, options.height)
    times = frame_times(rec.duration, fps, options.slowmo)
    start = time.perf_counter()
    with Offscreen(rec.model, options.width, options.height, tessellation=STICK_TESSELLATION) as screen:
        frames = LadderFrames(rec, options, screen)
        n = encode_frames(path, frames, screen, times, options, on_frame=on_frame, progress=progress)
    return VideoInfo(path, n, fps, options.width, options.height, n / fps, rec.duration, time.perf_counter() - start)


def render_ladder_image(
    rec: LadderRecording, t: float, options: LadderVideoOptions = LadderVideoOptions(), path: str | Path | None = None
) -> np.ndarray:
    """The frame of time ``t`` (s from the first step) as a top-down RGB image; also a PNG at
    ``path`` if given."""
    import imageio.v3 as iio

    rec = _check_recording(rec)
    check_number("t", t, low=0.0, high=rec.duration)
    if path is not None and Path(path).suffix.lower() != ".png":
        raise ParameterError(f"an image is written as PNG: {str(path)!r} must end in .png")
    with Offscreen(rec.model, options.width, options.height, tessellation=STICK_TESSELLATION) as screen:
        frames = LadderFrames(rec, options, screen)
        image = frames.image(frames.render(float(t), screen.new_buffer()))
    if path is not None:
        with atomic_path(path) as tmp:
            iio.imwrite(tmp, image, extension=".png")
    return image


__all__ = [
    "BAR_RGB",
    "CAMERA_SMOOTHING_S",
    "DEFAULT_FPS",
    "DEFAULT_SLOWMO",
    "GHOST_WINDOW_S",
    "LadderFrames",
    "LadderRecorder",
    "check_video",
    "LadderRecording",
    "LadderVideoOptions",
    "record_gait",
    "render_ladder",
    "render_ladder_image",
    "smooth",
]
