"""What a frame shows: the stick-diagram style (Fig. 7) and the realistic style.

Stick style, seen by the orthographic ``side`` camera (x right, z up): the model's own geoms
and sites are hidden; each link is a stick from its joint to its tip (link 1 hook1_tip ->
shoulder, link 2 shoulder -> hook2_tip, link 3 shoulder -> torso_tip), the joint lump a dot,
each bar a circle; earlier poses at a fixed interval are drawn as ghosts that fade with age;
hook2_tip leaves a trail. Colours are flat (no lights, full emission) on a white backdrop, so
a pixel shows exactly its geom's colour; depth along the camera axis (+y) orders the layers.

Realistic style: the model's visual geoms (groups 0-2) from the ``track`` camera, lit.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from brachiation_mj.errors import ModelFileError

STYLES: tuple[str, ...] = ("stick", "realistic")
#: Sites that define the sticks (MuJoCo names).
SITES: tuple[str, ...] = ("hook1_tip", "shoulder", "hook2_tip", "torso_tip")
#: Sticks as (from site index, to site index) into SITES: links 1, 2, 3.
STICKS: tuple[tuple[int, int], ...] = ((0, 1), (1, 2), (1, 3))

EMISSION = 0.7
BACKGROUND = np.array([1.0, 1.0, 1.0])
#: Link colours (link 1, link 2, link 3) as the model's materials: blue, red, green.
LINK_RGB = np.array([[0.20, 0.45, 0.85], [0.85, 0.30, 0.20], [0.25, 0.65, 0.35]])
DOT_RGB = np.array([0.10, 0.10, 0.10])
BAR_RGB = np.array([0.30, 0.30, 0.32])
TRAIL_RGB = np.array([0.55, 0.25, 0.60])

# Depth (world y) of each layer: the camera sits at y = -2 looking along +y.
_Y_POSE, _Y_DOT, _Y_TRAIL, _Y_GHOST, _Y_BAR, _Y_BACK = -0.02, -0.04, 0.10, 0.15, 0.30, 0.50


@dataclass(frozen=True)
class StickStyle:
    """Sizes (m, in the plane of motion) and timing of the stick diagram."""

    stick_radius: float = 0.0045
    dot_radius: float = 0.013
    trail_radius: float = 0.0015
    ghost_interval: float = 0.05  # s of swing time between ghosts
    ghost_floor: float = 0.3  # strength of the oldest ghost (1 = full colour)
    ghost_fade: float | None = None  # s over which a ghost fades; None: the motion's duration


def site_ids(model: mujoco.MjModel) -> np.ndarray:
    """The ids of :data:`SITES` in ``model``, in that order."""
    ids = []
    for name in SITES:
        i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)
        if i < 0:
            raise ModelFileError(f"the model has no site named {name!r} (needed to draw sticks)")
        ids.append(i)
    return np.array(ids)


def bar_circles(model: mujoco.MjModel) -> list[tuple[np.ndarray, float]]:
    """(centre (x, z), radius) of every geom whose name starts with ``bar``."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    out = []
    for g in range(model.ngeom):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
        if name.startswith("bar"):
            out.append((data.geom_xpos[g][[0, 2]].copy(), float(model.geom_size[g][0])))
    return out


def stick_option() -> mujoco.MjvOption:
    """Visual options of the stick style: no geom or site group drawn (the sticks are added to the scene)."""
    opt = mujoco.MjvOption()
    opt.geomgroup[:] = 0
    opt.sitegroup[:] = 0
    return opt


def realistic_option() -> mujoco.MjvOption:
    """Visual options of the realistic style: the world's and the robot's visual geoms, no sites."""
    opt = mujoco.MjvOption()
    opt.geomgroup[:] = 0
    opt.geomgroup[:3] = 1  # world (bars, floor) and the robot's visual geoms
    opt.sitegroup[:] = 0
    return opt


def set_flags(scene: mujoco.MjvScene, style: str, shadows: bool) -> None:
    """Set ``scene``'s render flags for ``style`` (shadows and reflections per ``shadows``)."""
    flags = scene.flags
    flags[mujoco.mjtRndFlag.mjRND_SHADOW] = int(shadows)
    flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = int(shadows)
    if style == "stick":
        flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = 0
        scene.nlight = 0  # flat colours: only emission


def faded(rgb: np.ndarray, strength: float) -> np.ndarray:
    """``rgb`` blended toward the background: strength 1 is the full colour, 0 invisible."""
    return BACKGROUND + (np.asarray(rgb) - BACKGROUND) * strength


class StickPainter:
    """Appends the stick diagram's geoms to a scene (after ``mjv_updateScene``).

    With ``inverted`` (the default) every colour is painted as its complement on the black
    background OpenGL clears to, and the finished image is inverted (255 - value): blending
    is linear, so the result equals painting on white, without drawing a full-screen
    backdrop (which costs about 20 % of a frame under multisampling on a CPU renderer).
    """

    def __init__(self, model: mujoco.MjModel, style: StickStyle = StickStyle(), inverted: bool = True):
        self.style = style
        self.inverted = inverted
        #: The bars :meth:`paint` draws, [(centre (x, z), radius)] in m; the model's by default.
        self.bars = bar_circles(model)
        self._eye = np.eye(3).ravel()
        # A cylinder's axis is its local z: turn it onto the world y axis (camera axis).
        self._along_y = np.array([1.0, 0, 0, 0, 0, -1, 0, 1, 0])
        self._rgba = np.ones(4, dtype=np.float32)
        self._size = np.zeros(3)
        self._pos = np.zeros(3)

    def _geom(self, scene: mujoco.MjvScene, kind, rgb, size=None, pos=None, mat=None):
        if scene.ngeom >= scene.maxgeom:
            raise ModelFileError(f"the scene's geom buffer ({scene.maxgeom}) is full")
        g = scene.geoms[scene.ngeom]
        scene.ngeom += 1
        self._rgba[:3] = (1.0 - np.asarray(rgb)) if self.inverted else rgb
        mujoco.mjv_initGeom(
            g,
            kind,
            self._size if size is None else size,
            self._pos if pos is None else pos,
            self._eye if mat is None else mat,
            self._rgba,
        )
        g.emission = EMISSION
        g.specular = 0.0
        g.shininess = 0.0
        g.castshadow = 0
        g.category = mujoco.mjtCatBit.mjCAT_DECOR
        return g

    def stick(self, scene, a, b, radius: float, rgb, y: float) -> None:
        """Append a capsule of ``radius`` (m) and colour ``rgb`` from ``a`` to ``b`` (world (x, z), m)
        in the plane at depth ``y`` (m)."""
        g = self._geom(scene, mujoco.mjtGeom.mjGEOM_CAPSULE, rgb)
        mujoco.mjv_connector(
            g, mujoco.mjtGeom.mjGEOM_CAPSULE, radius, np.array([a[0], y, a[1]]), np.array([b[0], y, b[1]])
        )

    def line(self, scene, a, b, width_px: float, rgb, y: float) -> None:
        """Append a line ``width_px`` pixels wide and of colour ``rgb`` from ``a`` to ``b`` (world
        (x, z), m) at depth ``y`` (m)."""
        g = self._geom(scene, mujoco.mjtGeom.mjGEOM_LINE, rgb)
        mujoco.mjv_connector(
            g, mujoco.mjtGeom.mjGEOM_LINE, width_px, np.array([a[0], y, a[1]]), np.array([b[0], y, b[1]])
        )

    def disc(self, scene, centre, radius: float, rgb, y: float) -> None:
        """Append a disc of ``radius`` (m) and colour ``rgb`` centred on ``centre`` (world (x, z), m),
        facing the camera, at depth ``y`` (m)."""
        self._geom(
            scene,
            mujoco.mjtGeom.mjGEOM_CYLINDER,
            rgb,
            size=np.array([radius, 0.001, 0.0]),
            pos=np.array([centre[0], y, centre[1]]),
            mat=self._along_y,
        )

    def backdrop(self, scene) -> None:
        """Append a large box of the background colour behind everything else (depth 0.5 m)."""
        self._geom(
            scene,
            mujoco.mjtGeom.mjGEOM_BOX,
            BACKGROUND,
            size=np.array([50.0, 0.001, 50.0]),
            pos=np.array([0.0, _Y_BACK, 0.0]),
        )

    def pose(self, scene, points: np.ndarray, strength: float = 1.0, y: float = _Y_POSE) -> None:
        """One pose from its four site points (4, 2) = (x, z) of SITES."""
        r = self.style.stick_radius
        for (i, j), rgb in zip(STICKS, LINK_RGB):
            self.stick(scene, points[i], points[j], r, faded(rgb, strength), y)
        self.disc(scene, points[1], self.style.dot_radius, faded(DOT_RGB, strength), y - 0.01)

    def paint(
        self,
        scene,
        points: np.ndarray | None,
        ghosts: list[tuple[np.ndarray, float]],
        trail: np.ndarray,
        line_px: float = 2.0,
    ) -> None:
        """Bars, trail (M, 2) as ``line_px`` wide lines, ghosts [(points, strength)] oldest
        first, then the current pose ``points`` (4, 2) in front."""
        if not self.inverted:
            self.backdrop(scene)
        for centre, radius in self.bars:
            self.disc(scene, centre, radius, BAR_RGB, _Y_BAR)
            self.disc(scene, centre, 0.55 * radius, BACKGROUND, _Y_BAR - 0.01)
        for k in range(len(trail) - 1):
            self.line(scene, trail[k], trail[k + 1], line_px, TRAIL_RGB, _Y_TRAIL)
        for n, (ghost, strength) in enumerate(ghosts):
            # Older ghosts lie further back; each ghost has its own depth slot.
            self.pose(scene, ghost, strength, _Y_GHOST + 0.003 * (len(ghosts) - n))
        if points is not None:
            self.pose(scene, points, 1.0, _Y_POSE)

    def ghost_strength(self, age: float, fade: float) -> float:
        """Colour strength of a ghost ``age`` s old: 0.8 when new, down to the floor at ``fade``."""
        floor = self.style.ghost_floor
        if fade <= 0:
            return floor
        return float(floor + (0.8 - floor) * max(0.0, 1.0 - age / fade))
