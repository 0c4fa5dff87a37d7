"""Offscreen rendering: stick-diagram (Fig. 7) and realistic videos, and the static diagram.

Import order matters: :mod:`brachiation_mj.gl_backend` (imported first here) imports ``mujoco`` with
OpenGL disabled; importing this package loads no GL library. The first render loads the backend
``MUJOCO_GL`` names (``egl`` when unset).

- :func:`render_trajectory` -- a saved :class:`~brachiation_mj.planning.trajectory.Trajectory` to
  MP4 (H.264, yuv420p) or GIF;
- :func:`stick_diagram` -- the whole swing as one PNG;
- :class:`FrameRecorder` -- ``record(physics_or_data)`` per step of a live episode, then
  ``write(path)``;
- :class:`VideoOptions` -- style (``stick`` or ``realistic``), size, fps, slow motion,
  overlay; :func:`frame_times` states the frame-count rule;
- :func:`render_image` -- one frame as an image (PNG);
- :mod:`brachiation_mj.render.ladder_video` -- the ladder video: ``LadderRecorder`` (a ``run_gait``
  frame callback), ``record_gait``, ``render_ladder`` (camera following the shoulder, bars numbered);
- :mod:`brachiation_mj.render.viewer` (imported on its own) -- dm_control's on-screen viewer
  with a policy running (``brachiation-mj view``).
"""

from pathlib import Path

import mujoco

from brachiation_mj import gl_backend  # noqa: F401  (must precede mujoco)
from brachiation_mj.mjcf.loader import load_model
from brachiation_mj.planning.trajectory import Trajectory
from brachiation_mj.render import ladder_video  # noqa: E402  (after the swing modules it builds on)
from brachiation_mj.render.motion import Motion
from brachiation_mj.render.recorder import FrameRecorder
from brachiation_mj.render.scene import STYLES, StickStyle
from brachiation_mj.render.video import (
    FORMATS,
    FrameCallback,
    Progress,
    VideoInfo,
    VideoOptions,
    frame_times,
    output_suffix,
    playback_label,
    render_image,
    render_motion,
    render_stick_diagram,
    slowmo_name,
)


def trajectory_model(traj: Trajectory) -> mujoco.MjModel:
    """The scene with the trajectory's robot (torque variant: only kinematics matter here)."""
    return load_model("torque", traj.robot, traj.motor)


def render_trajectory(
    traj: Trajectory,
    path: str | Path,
    options: VideoOptions = VideoOptions(),
    *,
    model: mujoco.MjModel | None = None,
    progress: Progress | None = None,
    on_frame: FrameCallback | None = None,
) -> VideoInfo:
    """Render a planned swing: qpos from ``traj.q`` (resampled with cubic Hermite splines)
    at each frame time, torques (U2, U3) from ``traj.u`` for the overlay."""
    model = trajectory_model(traj) if model is None else model
    return render_motion(model, Motion.from_trajectory(traj), path, options, progress=progress, on_frame=on_frame)


def stick_diagram(
    traj: Trajectory,
    path: str | Path,
    options: VideoOptions = VideoOptions(overlay=False),
    *,
    model: mujoco.MjModel | None = None,
) -> Path:
    """The whole swing as a static stick diagram (PNG), like the paper's Fig. 7."""
    model = trajectory_model(traj) if model is None else model
    return render_stick_diagram(model, Motion.from_trajectory(traj), path, options)


__all__ = [
    "FORMATS",
    "STYLES",
    "FrameRecorder",
    "Motion",
    "StickStyle",
    "VideoInfo",
    "VideoOptions",
    "frame_times",
    "ladder_video",
    "output_suffix",
    "playback_label",
    "render_image",
    "render_motion",
    "render_stick_diagram",
    "render_trajectory",
    "slowmo_name",
    "stick_diagram",
    "trajectory_model",
]
