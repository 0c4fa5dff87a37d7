"""Stick-diagram video: render + encode frame rate vs bare ``mujoco.Renderer.render``.

Both render the same scene (the stick style's geoms added to the same model with the same
tessellation, shadows and reflections off) at the same frame times. The baseline calls
``Renderer.update_scene`` + the same geoms + ``Renderer.render`` and keeps the pixels; the
pipeline renders, then encodes H.264 in ffmpeg via the background thread. Both rates count
frames 1..n-1 (frame 0 absorbs one-time warm-up) up to the last frame written. Goal:
pipeline >= 0.7 x baseline.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

from brachiation_mj import render  # noqa: I001  (brachiation_mj.gl_backend before mujoco)
from brachiation_mj.planning.trajectory import Trajectory
from brachiation_mj.render.motion import Motion
from brachiation_mj.render.scene import set_flags
from brachiation_mj.render.video import STICK_TESSELLATION, FrameBuilder, frame_times
from brachiation_mj.robot.dynamics import inverse_dynamics
from brachiation_mj.robot.params import FINAL_POSTURE, INITIAL_POSTURE, SWING_TIME

SIZES = ((1280, 720), (640, 480))
GOAL = 0.7


def _swing() -> Trajectory:
    T = SWING_TIME
    t = np.linspace(0.0, T, 71)
    q0, q1 = np.array(INITIAL_POSTURE), np.array(FINAL_POSTURE)
    w = np.pi / T
    q = q0 + np.outer((1 - np.cos(w * t)) / 2, q1 - q0)
    qd = np.outer(w / 2 * np.sin(w * t), q1 - q0)
    qdd = np.outer(w**2 / 2 * np.cos(w * t), q1 - q0)
    u = np.asarray(inverse_dynamics(q, qd, qdd))[:, 1:]
    return Trajectory(t, q, qd, qdd, u, method="benchmark-cosine")


def _baseline_fps(model, motion, options, times) -> float:
    """Bare mujoco.Renderer on the same scene: update_scene, the same geoms, render()."""
    quality = model.vis.quality
    saved = (quality.numslices, quality.numstacks)
    quality.numslices, quality.numstacks = STICK_TESSELLATION
    try:
        renderer = mujoco.Renderer(model, options.height, options.width)
    finally:
        quality.numslices, quality.numstacks = saved
    with renderer:
        builder = FrameBuilder(model, motion, options, None)  # only for its geoms
        data = mujoco.MjData(model)
        start = None
        for k, t in enumerate(times):
            qpos, _ = motion.at(t)
            data.qpos[:] = qpos[0]
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, "side", builder.option)
            set_flags(renderer.scene, "stick", False)
            builder.decorate(renderer.scene, float(t))
            renderer.render()
            if k == 0:
                start = time.perf_counter()
        return (len(times) - 1) / (time.perf_counter() - start)


def _pipeline_fps(traj, options, tmp: Path) -> float:
    stamps = []
    render.render_trajectory(
        traj, tmp / "bench.mp4", options, progress=lambda done, total, what: stamps.append(time.perf_counter())
    )
    end = time.perf_counter()  # after the encoder has written the last frame
    return (len(stamps) - 1) / (end - stamps[0])


def run(quick: bool) -> list[dict]:
    traj = _swing()
    slowmo = 1.5 if quick else 4.0
    repeats = 1 if quick else 2
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for width, height in SIZES:
            options = render.VideoOptions(width=width, height=height, fps=60, slowmo=slowmo)
            model = render.trajectory_model(traj)
            motion = Motion.from_trajectory(traj)
            times = frame_times(motion.duration, 60.0, slowmo)
            base, ours = [], []
            for _ in range(repeats):  # interleaved, best of each: other load hits both alike
                base.append(_baseline_fps(model, motion, options, times))
                ours.append(_pipeline_fps(traj, options, Path(tmp)))
            b, o = max(base), max(ours)
            results.append(
                {
                    "name": f"stick video render+encode {width}x{height} ({len(times)} frames)",
                    "value": round(o, 2),
                    "unit": "frames/s",
                    "baseline_name": f"bare mujoco.Renderer.render, same scene {width}x{height}",
                    "baseline_value": round(b, 2),
                    "ratio": round(o / b, 3),
                    "goal": f">= {GOAL}x baseline",
                    "met": bool(o / b >= GOAL),
                }
            )
    return results


if __name__ == "__main__":
    import json
    import sys

    for row in run(quick="--quick" in sys.argv):
        print(json.dumps(row))
