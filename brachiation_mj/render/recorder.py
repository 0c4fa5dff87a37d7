"""Record a live episode (a dm_control Physics or MuJoCo MjData per step), then render it.

``record`` stores only the state (time, qpos, joint torques), so recording costs microseconds
per step; ``write`` renders the video afterwards at the video's own frame rate, interpolating
the recorded states, through the same pipeline as a saved trajectory.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from brachiation_mj.errors import StateError
from brachiation_mj.render.motion import Motion, joint_torques
from brachiation_mj.render.video import (
    Progress,
    VideoInfo,
    VideoOptions,
    render_motion,
    render_stick_diagram,
)


def _unwrap(physics_or_data) -> tuple[mujoco.MjModel | None, mujoco.MjData]:
    """(model or None, data) from a dm_control Physics, a (model, data) pair or an MjData."""
    if isinstance(physics_or_data, mujoco.MjData):
        return None, physics_or_data
    if isinstance(physics_or_data, tuple) and len(physics_or_data) == 2:
        return physics_or_data[0], physics_or_data[1]
    model = getattr(getattr(physics_or_data, "model", None), "ptr", None)
    data = getattr(getattr(physics_or_data, "data", None), "ptr", None)
    if isinstance(model, mujoco.MjModel) and isinstance(data, mujoco.MjData):
        return model, data
    raise StateError(
        f"cannot record a {type(physics_or_data).__name__}: pass a dm_control Physics, "
        "a mujoco.MjData or a (MjModel, MjData) pair"
    )


class FrameRecorder:
    """Collects states as an episode runs; ``write(path)`` renders them.

    ``model`` is the model to draw with (it needs the sites hook1_tip, shoulder, hook2_tip,
    torso_tip and the cameras); by default the model of the first recorded Physics.
    """

    def __init__(self, model: mujoco.MjModel | None = None, options: VideoOptions = VideoOptions()):
        self.model = model
        self.options = options
        self._t: list[float] = []
        self._qpos: list[np.ndarray] = []
        self._torque: list[np.ndarray] = []

    def __len__(self) -> int:
        return len(self._t)

    def clear(self) -> None:
        """Forget every recorded state."""
        self._t.clear()
        self._qpos.clear()
        self._torque.clear()

    def record(self, physics_or_data, t: float | None = None) -> None:
        """Store the current state; ``t`` defaults to the data's own time (s). A time not
        after the previous one replaces that sample (e.g. a reset)."""
        model, data = _unwrap(physics_or_data)
        if self.model is None:
            if model is None:
                raise StateError("FrameRecorder needs a model: pass model= or a Physics")
            self.model = model
        if data.qpos.shape[0] != self.model.nq:
            raise StateError(f"recorded qpos has {data.qpos.shape[0]} entries, the model has nq={self.model.nq}")
        t = float(data.time if t is None else t)
        while self._t and t <= self._t[-1]:
            if t < self._t[-1]:
                self.clear()  # time went back: a new episode
                break
            self._t.pop()
            self._qpos.pop()
            self._torque.pop()
        self._t.append(t)
        self._qpos.append(np.array(data.qpos))
        self._torque.append(joint_torques(self.model, data))

    def motion(self) -> Motion:
        """The states recorded so far as a :class:`~brachiation_mj.render.motion.Motion` (times in s,
        qpos, torques in N m); StateError if nothing was recorded."""
        if not self._t:
            raise StateError("nothing recorded yet")
        return Motion(np.array(self._t), np.array(self._qpos), np.array(self._torque))

    def write(
        self, path: str | Path, *, slowmo: float | None = None, progress: Progress | None = None, on_frame=None
    ) -> VideoInfo:
        """Render the recorded episode to ``path`` (.mp4 or .gif); ``slowmo`` overrides the
        options' slow-motion factor (2 = half speed)."""
        from dataclasses import replace

        motion = self.motion()
        options = self.options if slowmo is None else replace(self.options, slowmo=slowmo)
        return render_motion(self.model, motion, path, options, progress=progress, on_frame=on_frame)

    def write_stick_diagram(self, path: str | Path) -> Path:
        """The recorded episode as a static stick diagram (PNG)."""
        from dataclasses import replace

        return render_stick_diagram(self.model, self.motion(), path, replace(self.options, overlay=False))
