"""Videos (MP4 or GIF) and the static stick diagram (PNG) of a motion.

Frame rule: a motion of duration T played at ``slowmo`` (2 = half speed) lasts D = T * slowmo
seconds of video; it has ``n = round(D * fps) + 1`` frames, one every 1/fps s of video from
the first instant through the last, so frame k shows swing time ``t_k = min(k / (fps *
slowmo), T)`` (for T = 0.7 s at 60 fps: 43 frames, the last exactly at T). ``round`` is
round-half-up.

Pipeline: the main thread renders into a small pool of reused buffers while a background
thread hands finished frames to the encoder (ffmpeg, a separate process, flips the rows
OpenGL reads bottom-up with its ``vflip`` filter). Every output is written under a temporary
name and renamed (:func:`brachiation_mj.atomic.atomic_path`), so an exception or an interrupt
leaves no file.
"""

from __future__ import annotations

import math
import queue
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Protocol

import imageio.v3 as iio
import mujoco
import numpy as np

from brachiation_mj.atomic import atomic_path
from brachiation_mj.errors import ParameterError, StateError
from brachiation_mj.render.motion import Motion, PoseSampler
from brachiation_mj.render.offscreen import Offscreen, check_size
from brachiation_mj.render.scene import (
    STYLES,
    StickPainter,
    StickStyle,
    realistic_option,
    set_flags,
    stick_option,
)

FORMATS: tuple[str, ...] = (".mp4", ".gif")
DEFAULT_FPS = {".mp4": 60.0, ".gif": 50.0}
MAX_FPS = 240.0
#: x264 settings: constant quality 18 (visually lossless for flat colours), superfast preset
#: (a fifth less CPU than veryfast for twice the file size; the CPU is shared with rendering).
X264_PARAMS = ["-preset", "superfast", "-crf", "18"]
#: Capsule/cylinder tessellation (slices, stacks) of the stick style: sticks are 7 px wide at
#: 720 p, so 12 slices look round while costing a third of MuJoCo's default (28, 16).
STICK_TESSELLATION = (12, 6)

from brachiation_mj.checks import Progress, report  # noqa: E402  (the one progress type)

FrameCallback = Callable[[int, np.ndarray], None]


@dataclass(frozen=True)
class VideoOptions:
    """How to render. ``fps`` None means 60 for MP4 and 50 for GIF (GIF frame delays are
    whole centiseconds, so a GIF's fps must divide 100). ``shadows`` None means off for the
    stick style, on for the realistic one; ``camera`` None means ``side`` / ``track``."""

    style: str = "stick"
    width: int = 1280
    height: int = 720
    fps: float | None = None
    slowmo: float = 1.0
    overlay: bool = True
    shadows: bool | None = None
    camera: str | None = None
    stick: StickStyle = field(default_factory=StickStyle)
    target_bar: str = "bar_target"

    def __post_init__(self) -> None:
        if self.style not in STYLES:
            raise ParameterError(f"unknown style {self.style!r}; valid: {', '.join(STYLES)}")
        if self.fps is not None and not (
            isinstance(self.fps, (int, float)) and math.isfinite(self.fps) and 0 < self.fps <= MAX_FPS
        ):
            raise ParameterError(f"fps must be a number in (0, {MAX_FPS:g}], got {self.fps!r}")
        if not (isinstance(self.slowmo, (int, float)) and math.isfinite(self.slowmo) and 0.01 <= self.slowmo <= 100):
            raise ParameterError(f"slowmo must be a number in [0.01, 100], got {self.slowmo!r}")

    @property
    def camera_name(self) -> str:
        """The camera rendered from: ``camera`` if set, else ``side`` for the stick style and
        ``track`` for the realistic one."""
        return self.camera or ("side" if self.style == "stick" else "track")

    @property
    def shadows_on(self) -> bool:
        """Whether shadows are drawn: ``shadows`` if set, else only in the realistic style."""
        return self.style == "realistic" if self.shadows is None else bool(self.shadows)

    def fps_for(self, suffix: str) -> float:
        """The frame rate (frames/s) of a video with file ``suffix`` (``.mp4`` or ``.gif``): ``fps``
        or that format's default; ParameterError for a GIF rate whose frame delay is not a whole
        number of centiseconds."""
        fps = DEFAULT_FPS[suffix] if self.fps is None else float(self.fps)
        if suffix == ".gif" and abs(100.0 / fps - round(100.0 / fps)) > 1e-9:
            raise ParameterError(f"a GIF's fps must divide 100 (frame delays are whole centiseconds), got {fps:g}")
        return fps


@dataclass(frozen=True)
class VideoInfo:
    """A written video: its file, frame count, rate (fps), size (px) and durations (s)."""

    path: Path
    frames: int
    fps: float
    width: int
    height: int
    duration: float  # s of video (frames / fps)
    motion_time: float  # s of motion shown
    render_seconds: float  # wall time

    def summary(self) -> dict[str, Any]:
        """The video's frames, rate, size and durations as JSON-ready values (``duration_s``,
        ``motion_time_s``); the file and the wall time are the caller's to add."""
        return {
            "frames": self.frames,
            "fps": self.fps,
            "width": self.width,
            "height": self.height,
            "duration_s": self.duration,
            "motion_time_s": self.motion_time,
        }


def frame_times(duration: float, fps: float, slowmo: float = 1.0) -> np.ndarray:
    """Motion times of the frames (see the module docstring for the rule)."""
    if not (math.isfinite(duration) and duration >= 0):
        raise ParameterError(f"motion duration must be finite and >= 0, got {duration!r}")
    n = int(math.floor(duration * slowmo * fps + 0.5)) + 1
    return np.minimum(np.arange(n) / (fps * slowmo), duration)


def playback_label(slowmo: float) -> str:
    """The overlay's playback speed: ``real time`` or e.g. ``4x slow motion``."""
    return "real time" if slowmo == 1 else f"{slowmo:g}x slow motion"


def slowmo_name(path: str | Path, slowmo: float) -> Path:
    """``swing.mp4`` played at ``slowmo`` 4 is named ``swing_4x.mp4`` (real time: unchanged)."""
    path = Path(path)
    return path if slowmo == 1 else path.with_name(f"{path.stem}_{slowmo:g}x{path.suffix}")


def output_suffix(path: str | Path) -> str:
    """The video file's suffix (lower case), one of :data:`FORMATS`; ParameterError otherwise."""
    suffix = Path(path).suffix.lower()
    if suffix not in FORMATS:
        raise ParameterError(f"cannot write video {str(path)!r}: the name must end in {' or '.join(FORMATS)}")
    return suffix


# ---------------------------------------------------------------------------- frames


class FrameBuilder:
    """Renders the frame of a motion at any time into a buffer (rows bottom-up)."""

    def __init__(self, model: mujoco.MjModel, motion: Motion, options: VideoOptions, offscreen: Offscreen | None):
        self.model = model
        self.motion = motion
        self.options = options
        self.screen = offscreen
        self.data = mujoco.MjData(model)
        self.style = options.stick
        self.option = stick_option() if options.style == "stick" else realistic_option()
        self.inverted = options.style == "stick"
        self.painter = StickPainter(model, options.stick, inverted=self.inverted)
        self.sampler = PoseSampler(model)
        interval = options.stick.ghost_interval
        self.ghost_t = np.arange(0.0, motion.duration + 1e-9, interval) if interval > 0 else np.zeros(0)
        self.ghost_points = (
            self.sampler.points(motion.at(self.ghost_t)[0]) if self.ghost_t.size else np.zeros((0, 4, 2))
        )
        self.trail_t = np.linspace(0.0, motion.duration, max(2, int(motion.duration / 0.005) + 1))
        self.trail_points = self.sampler.points(motion.at(self.trail_t)[0])[:, 2]
        self.fade = options.stick.ghost_fade if options.stick.ghost_fade is not None else max(motion.duration, 1e-9)
        bar = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, options.target_bar)
        self._bar = None
        if bar >= 0:
            mujoco.mj_kinematics(model, self.data)
            self._bar = self.data.geom_xpos[bar][[0, 2]].copy()

    def image(self, buf: np.ndarray) -> np.ndarray:
        """A rendered buffer as a top-down RGB image in true colours (a new array)."""
        image = buf[::-1]
        return 255 - image if self.inverted else image.copy()

    def _overlay(self, t: float, torque: np.ndarray, hand: np.ndarray) -> tuple[str, str]:
        left, right = ["time", "playback"], [f"{t:.3f} s", playback_label(self.options.slowmo)]
        for name, u in zip(("U2", "U3"), torque):
            if np.isfinite(u):
                left.append(f"torque {name}")
                right.append(f"{u:+.3f} N m")
        if self._bar is not None:
            left.append(f"hook 2 to {self.options.target_bar}")
            right.append(f"{1000 * float(np.hypot(*(hand - self._bar))):.1f} mm")
        return "\n".join(left), "\n".join(right)

    def decorate(
        self, scene: mujoco.MjvScene, t: float, ghosts_until: float | None = None, points: np.ndarray | None = None
    ) -> np.ndarray:
        """Append the stick geoms of time ``t`` to ``scene`` (any scene filled from this
        model, e.g. a ``mujoco.Renderer``'s); returns the pose's site points (4, 2)."""
        if points is None:
            points = self.sampler.points(self.motion.at(t)[0])[0]
        until = t if ghosts_until is None else ghosts_until
        shown = self.ghost_t <= until + 1e-9
        ghosts = [
            (p, self.painter.ghost_strength(until - gt, self.fade))
            for p, gt in zip(self.ghost_points[shown], self.ghost_t[shown])
        ]
        trail = np.concatenate([self.trail_points[self.trail_t < t], points[2][None]])
        line_px = max(1.0, 2.0 * self.options.height / 720)
        self.painter.paint(scene, points, ghosts, trail, line_px)
        return points

    def render(self, t: float, out: np.ndarray, ghosts_until: float | None = None) -> np.ndarray:
        """Render the frame of time ``t`` into ``out`` (rows bottom-up, colours inverted in
        the stick style: see :meth:`image`)."""
        screen = self.screen
        if screen is None:
            raise StateError("this builder was made without an offscreen context: nothing to render into")
        qpos, torque = self.motion.at(t)
        self.data.qpos[:] = qpos[0]
        mujoco.mj_forward(self.model, self.data)
        screen.update(self.data, self.options.camera_name, self.option)
        set_flags(screen.scene, self.options.style, self.options.shadows_on)
        points = self.sampler.points(qpos)[0]
        if self.options.style == "stick":
            self.decorate(screen.scene, t, ghosts_until, points)
        overlay = self._overlay(t, torque[0], points[2]) if self.options.overlay else None
        return screen.render(out, overlay)


# ---------------------------------------------------------------------------- encoders


class Mp4Sink:
    """Streams bottom-up frames to ffmpeg, which flips (and, for inverted frames, negates)
    them in its own process."""

    def __init__(self, path: Path, width: int, height: int, fps: float, inverted: bool):
        import imageio_ffmpeg

        filters = "vflip,negate" if inverted else "vflip"
        self._gen = imageio_ffmpeg.write_frames(
            str(path),
            (width, height),
            fps=fps,
            codec="libx264",
            pix_fmt_in="rgb24",
            pix_fmt_out="yuv420p",
            quality=None,
            macro_block_size=1,
            ffmpeg_log_level="error",
            output_params=["-vf", filters, *X264_PARAMS, "-f", "mp4"],
        )
        self._gen.send(None)

    def write(self, frame: np.ndarray) -> None:
        """Send one bottom-up frame to ffmpeg."""
        self._gen.send(frame)

    def close(self) -> None:
        """Finish the video: ffmpeg writes the file."""
        self._gen.close()


class GifSink:
    """Collects bottom-up frames (flipped, and for inverted frames negated) and writes them as
    one looping GIF at :meth:`close`."""

    def __init__(self, path: Path, width: int, height: int, fps: float, inverted: bool):
        self._inverted = inverted
        self._path = path
        self._ms = 1000.0 / fps
        self._frames: list[np.ndarray] = []

    def write(self, frame: np.ndarray) -> None:
        """Keep one bottom-up frame (flipped, negated if inverted) for the GIF."""
        image = frame[::-1]
        self._frames.append(255 - image if self._inverted else image.copy())

    def close(self) -> None:
        """Write the frames kept as one looping GIF."""
        iio.imwrite(self._path, np.stack(self._frames), extension=".gif", plugin="pillow", duration=self._ms, loop=0)


def render_pipeline(
    n: int,
    render: Callable[[int, np.ndarray], np.ndarray],
    new_buffer,
    sink,
    on_frame: Callable[[int, np.ndarray], None] | None,
    progress: Progress | None,
    n_buffers: int = 3,
) -> None:
    """Render frames 0..n-1 here while a thread feeds ``sink``; buffers are reused."""
    free: queue.Queue = queue.Queue()
    for _ in range(n_buffers):
        free.put(new_buffer())
    filled: queue.Queue = queue.Queue()
    failure: list[BaseException] = []

    def encode() -> None:
        try:
            while (item := filled.get()) is not None:
                sink.write(item)
                free.put(item)
        except BaseException as exc:  # reported in the main thread
            failure.append(exc)

    worker = threading.Thread(target=encode, name="brachiation-encoder", daemon=True)
    worker.start()
    try:
        for k in range(n):
            while True:
                if failure:
                    raise failure[0]
                try:
                    buf = free.get(timeout=0.05)
                    break
                except queue.Empty:
                    continue
            render(k, buf)
            if on_frame is not None:
                on_frame(k, buf)
            filled.put(buf)
            report(progress, k + 1, n, "frames")
    finally:
        filled.put(None)
        worker.join()
    if failure:
        raise failure[0]


# ---------------------------------------------------------------------------- public


class FrameSource(Protocol):
    """What :func:`encode_frames` draws from: the frame at any time into a screen buffer, and a
    buffer as the top-down RGB image a frame callback receives."""

    @property
    def inverted(self) -> bool:
        """Whether the buffers hold complemented colours (255 - value), as the stick style paints."""

    def render(self, t: float, out: np.ndarray, /) -> np.ndarray:
        """Render the frame at time ``t`` (s) into the screen buffer ``out`` (rows bottom-up) and
        return it."""

    def image(self, buf: np.ndarray, /) -> np.ndarray:
        """The buffer ``buf`` as a top-down RGB image in true colours."""


class _SizedOptions(Protocol):
    @property
    def width(self) -> int: ...

    @property
    def height(self) -> int: ...

    def fps_for(self, suffix: str, /) -> float: ...


def encode_frames(
    path: Path,
    source: FrameSource,
    screen: Offscreen,
    times: np.ndarray,
    options: _SizedOptions,
    *,
    on_frame: FrameCallback | None = None,
    progress: Progress | None = None,
) -> int:
    """Render ``source`` at ``times`` (s) on ``screen`` and encode the frames to ``path`` (.mp4
    through ffmpeg, .gif otherwise) at ``options``' size and frame rate, atomically: rendering
    and encoding overlap (:func:`render_pipeline`). Returns the number of frames written."""
    suffix = path.suffix.lower()
    fps = options.fps_for(suffix)
    callback = None if on_frame is None else (lambda k, buf: on_frame(k, source.image(buf)))
    with atomic_path(path) as tmp:
        sink_cls = Mp4Sink if suffix == ".mp4" else GifSink
        sink = sink_cls(tmp, options.width, options.height, fps, source.inverted)
        try:
            render_pipeline(
                len(times),
                lambda k, buf: source.render(float(times[k]), buf),
                screen.new_buffer,
                sink,
                callback,
                progress,
            )
        finally:
            sink.close()
    return len(times)


def _screen(model: mujoco.MjModel, options: VideoOptions) -> Offscreen:
    tess = STICK_TESSELLATION if options.style == "stick" else None
    return Offscreen(model, options.width, options.height, tessellation=tess)


def render_motion(
    model: mujoco.MjModel,
    motion: Motion,
    path: str | Path,
    options: VideoOptions = VideoOptions(),
    *,
    progress: Progress | None = None,
    on_frame: FrameCallback | None = None,
) -> VideoInfo:
    """Render ``motion`` of ``model`` to ``path`` (.mp4 or .gif by extension)."""
    path = Path(path)
    suffix = output_suffix(path)
    fps = options.fps_for(suffix)
    check_size(model, options.width, options.height)
    if suffix == ".mp4" and (options.width % 2 or options.height % 2):
        raise ParameterError(f"an MP4 (yuv420p) needs an even width and height, got {options.width}x{options.height}")
    times = frame_times(motion.duration, fps, options.slowmo)
    start = time.perf_counter()
    with _screen(model, options) as screen:
        builder = FrameBuilder(model, motion, options, screen)
        frames = encode_frames(path, builder, screen, times, options, on_frame=on_frame, progress=progress)
    return VideoInfo(
        path, frames, fps, options.width, options.height, frames / fps, motion.duration, time.perf_counter() - start
    )


def render_stick_diagram(
    model: mujoco.MjModel, motion: Motion, path: str | Path, options: VideoOptions = VideoOptions(overlay=False)
) -> Path:
    """The static stick diagram (Fig. 7): every ghost over the whole swing, the final pose in
    full colour, the whole hook2_tip trail; PNG, rendered like the video's frames."""
    path = Path(path)
    if path.suffix.lower() != ".png":
        raise ParameterError(f"the stick diagram is a PNG: {str(path)!r} must end in .png")
    options = replace(options, style="stick")
    with _screen(model, options) as screen:
        builder = FrameBuilder(model, motion, options, screen)
        image = builder.image(builder.render(motion.duration, screen.new_buffer()))
        with atomic_path(path) as tmp:
            iio.imwrite(tmp, image, extension=".png")
    return path


def render_image(
    model: mujoco.MjModel,
    motion: Motion,
    t: float,
    options: VideoOptions = VideoOptions(overlay=False),
    path: str | Path | None = None,
) -> np.ndarray:
    """The frame of time ``t`` (s) of ``motion`` as a top-down RGB image (H, W, 3) uint8,
    rendered exactly like a video frame; also written to ``path`` (PNG) if given."""
    if not (isinstance(t, (int, float)) and math.isfinite(t) and 0 <= t <= motion.duration):
        raise ParameterError(f"t must be a time in [0, {motion.duration:g}] s, got {t!r}")
    if path is not None and Path(path).suffix.lower() != ".png":
        raise ParameterError(f"an image is written as PNG: {str(path)!r} must end in .png")
    check_size(model, options.width, options.height)
    with _screen(model, options) as screen:
        builder = FrameBuilder(model, motion, options, screen)
        image = builder.image(builder.render(float(t), screen.new_buffer()))
    if path is not None:
        with atomic_path(path) as tmp:
            iio.imwrite(tmp, image, extension=".png")
    return image
