"""Render docs/realistic.png: the realistic style at the initial posture (paper order
theta1 = -25 deg, theta2 = -155 deg, theta3 = +25 deg), the whole robot and two close-ups
(the shoulder with its two motor + gearhead housings, link 1's J hook on the pivot bar).

    MUJOCO_GL=egl python docs/realistic.py [OUT.png]
"""

import sys
from pathlib import Path

import numpy as np

from brachiation_mj import render  # noqa: I001  (imports brachiation_mj.gl_backend before mujoco)
from brachiation_mj.atomic import atomic_path
from brachiation_mj.mjcf.loader import make_spec
from brachiation_mj.render.motion import Motion
from brachiation_mj.robot.params import INITIAL_POSTURE

#: (name, eye (m), target (m), vertical field of view (deg), width, height (px))
VIEWS = (
    ("whole", (0.10, -0.95, -0.02), (-0.11, 0.0, -0.24), 45, 720, 540),
    ("shoulder", (0.08, -0.30, -0.18), (-0.125, 0.0, -0.27), 30, 360, 270),
    ("hook", (0.09, -0.16, 0.07), (0.0, 0.0, 0.0), 30, 360, 270),
)


def views_model():
    spec = make_spec("torque")
    for name, eye, target, fovy, _, _ in VIEWS:
        eye, target = np.array(eye), np.array(target)
        forward = (target - eye) / np.linalg.norm(target - eye)
        right = np.cross(forward, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        up = np.cross(right, forward)
        spec.worldbody.add_camera(name=name, pos=eye, xyaxes=[*right, *up], fovy=fovy)
    return spec.compile()


def main(out: str = str(Path(__file__).with_name("realistic.png"))) -> None:
    import imageio.v3 as iio

    model = views_model()
    q = np.array(INITIAL_POSTURE)[[0, 2, 1]]  # paper order (theta1, theta2, theta3) -> MuJoCo's
    motion = Motion(np.array([0.0]), q[None], np.full((1, 2), np.nan))
    images = [
        render.render_image(
            model,
            motion,
            0.0,
            render.VideoOptions(style="realistic", width=w, height=h, overlay=False, camera=name, shadows=True),
        )
        for name, _, _, _, w, h in VIEWS
    ]
    picture = np.concatenate([images[0], np.concatenate(images[1:], axis=0)], axis=1)
    with atomic_path(out) as tmp:
        iio.imwrite(tmp, picture, extension=".png")


if __name__ == "__main__":
    main(*sys.argv[1:])
