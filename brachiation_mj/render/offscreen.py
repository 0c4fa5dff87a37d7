"""One offscreen MuJoCo rendering context that renders into a caller's buffer.

Like ``mujoco.Renderer`` (same public GL calls), but it reuses the caller's pixel buffer,
leaves the rows bottom-up as OpenGL reads them (the video encoder flips them for free), and
can draw a text overlay with ``mjr_overlay`` in the same pass.
"""

from __future__ import annotations

import mujoco
import numpy as np

from brachiation_mj import gl_backend
from brachiation_mj.errors import ParameterError


def check_size(model: mujoco.MjModel, width: int, height: int) -> None:
    """Image size within 16 px and the model's offscreen buffer (``<visual><global offwidth>``)."""
    for name, value, limit in (
        ("width", width, model.vis.global_.offwidth),
        ("height", height, model.vis.global_.offheight),
    ):
        if not isinstance(value, (int, np.integer)) or isinstance(value, bool):
            raise ParameterError(f"image {name} must be an integer, got {value!r}")
        if not 16 <= value <= limit:
            raise ParameterError(
                f"image {name} {value} px is outside [16, {limit}] (the model's offscreen buffer "
                f"is {model.vis.global_.offwidth}x{model.vis.global_.offheight})"
            )


def _font_scale(height: int) -> int:
    """mjtFontScale (50..300 in steps of 50) that keeps text about 2.5 % of the image height."""
    return int(min(300, max(100, 50 * round(height / 480 * 100 / 50))))


def make_mjr_context(
    model: mujoco.MjModel, font_scale: int, tessellation: tuple[int, int] | None = None
) -> mujoco.MjrContext:
    """An MjrContext for the current GL context, with ``tessellation`` (slices, stacks) for
    the built-in capsule/cylinder/sphere meshes if given."""
    quality = model.vis.quality
    saved = (quality.numslices, quality.numstacks)
    if tessellation is not None:
        quality.numslices, quality.numstacks = tessellation
    try:
        return mujoco.MjrContext(model, font_scale)
    finally:
        quality.numslices, quality.numstacks = saved


class Offscreen:
    """A GL context, MuJoCo render context and scene for ``width`` x ``height`` images."""

    def __init__(
        self,
        model: mujoco.MjModel,
        width: int,
        height: int,
        max_geom: int = 4000,
        tessellation: tuple[int, int] | None = None,
    ):
        """``tessellation`` (slices, stacks) overrides the model's ``<visual><quality
        numslices numstacks>`` for this context's built-in meshes (the model is restored)."""
        check_size(model, width, height)
        context_cls = gl_backend.context_class()
        self.model = model
        self.width = int(width)
        self.height = int(height)
        self._context = context_cls(self.width, self.height)
        self._context.make_current()
        self._mjr = make_mjr_context(model, _font_scale(self.height), tessellation)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self._mjr)
        self.scene = mujoco.MjvScene(model, maxgeom=max_geom)
        self.camera = mujoco.MjvCamera()
        self._rect = mujoco.MjrRect(0, 0, self.width, self.height)

    def new_buffer(self) -> np.ndarray:
        """An empty ``(height, width, 3)`` uint8 buffer to render into."""
        return np.empty((self.height, self.width, 3), dtype=np.uint8)

    def update(self, data: mujoco.MjData, camera: str, option: mujoco.MjvOption) -> None:
        """Fill the scene from ``data`` as seen by the model's camera named ``camera``."""
        cam_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if cam_id < 0:
            raise ParameterError(f"the model has no camera named {camera!r}")
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self.camera.fixedcamid = cam_id
        mujoco.mjv_updateScene(
            self.model, data, option, None, self.camera, mujoco.mjtCatBit.mjCAT_ALL.value, self.scene
        )

    def char_width_px(self) -> float:
        """Mean width (px) of a digit in the normal font."""
        widths = self._mjr.charWidth
        return float(np.mean([widths[ord(c)] for c in "0123456789"]))

    def render(self, out: np.ndarray, overlay: tuple[str, str] | None = None, texts=None) -> np.ndarray:
        """Render the scene into ``out`` (H, W, 3) uint8, rows bottom-up; returns ``out``.
        ``texts``: [(text, x, y, rgb)] drawn with ``mjr_text`` at relative coordinates (0..1
        from the bottom left) before the overlay."""
        self._context.make_current()
        mujoco.mjr_render(self._rect, self.scene, self._mjr)
        for text, x, y, rgb in texts or ():
            mujoco.mjr_text(
                mujoco.mjtFont.mjFONT_NORMAL,
                text,
                self._mjr,
                float(x),
                float(y),
                float(rgb[0]),
                float(rgb[1]),
                float(rgb[2]),
            )
        if overlay is not None:
            mujoco.mjr_overlay(
                mujoco.mjtFont.mjFONT_NORMAL,
                mujoco.mjtGridPos.mjGRID_BOTTOMLEFT,
                self._rect,
                overlay[0],
                overlay[1],
                self._mjr,
            )
        mujoco.mjr_readPixels(out, None, self._rect, self._mjr)
        return out

    def close(self) -> None:
        """Free the MuJoCo render context and the GL context (safe to call twice)."""
        if self._mjr is not None:
            self._context.make_current()
            self._mjr.free()
            self._mjr = None
        if self._context is not None:
            self._context.free()
            self._context = None

    def __enter__(self) -> Offscreen:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
