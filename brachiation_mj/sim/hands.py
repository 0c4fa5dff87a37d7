"""A hand of the robot in a running simulation: open, close, release, touch, grasp.

:class:`Hand` binds a :class:`~brachiation_mj.mjcf.hands.HandSpec` (the hand rule, see
:mod:`brachiation_mj.mjcf.hands`) to an ``mujoco.MjModel`` / ``mujoco.MjData`` pair. The
dm_control task and the verification both let go of bar_rear through it, so they open the
same geoms and close the hand at the same step.

Opening writes ``geom_contype`` / ``geom_conaffinity`` of the model (0 while open, the
model's own values when closed); a grasp activates the connect equality
``mjcf.hands.grasp_equality(hand, bar)`` (added by ``mjcf.hands.add_grasp``, or one per bar in
the free model of :mod:`brachiation_mj.mjcf.free`). On the free model a grasp also switches
the hook friction on: the damping of the hand's tendon ``HandSpec.hook_tendon`` becomes mu1
(``mjcf.free.hook_friction``), and a release sets it to 0, as ``mjcf.free.hold`` / ``release``
do. Models without the tendon (the pinned scene) have their hook friction on the pivot joint.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from brachiation_mj.errors import ModelFileError, StateError
from brachiation_mj.mjcf.free import MU1_NUMERIC
from brachiation_mj.mjcf.hands import HandSpec, grasp_equality


def _id(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str) -> int:
    i = mujoco.mj_name2id(model, kind, name)
    if i < 0:
        raise ModelFileError(f"the model has no {kind.name[6:].lower()} named {name!r}")
    return i


class Hand:
    """``spec``'s hand in ``model`` / ``data`` (raw MuJoCo structs, read and written in place)."""

    def __init__(self, spec: HandSpec, model: mujoco.MjModel, data: mujoco.MjData):
        self.spec = spec
        self._m, self._d = model, data
        self._site = _id(model, mujoco.mjtObj.mjOBJ_SITE, spec.tip_site)
        self._open_ids = tuple(_id(model, mujoco.mjtObj.mjOBJ_GEOM, g) for g in spec.open_geoms)
        self._finger_ids = frozenset(_id(model, mujoco.mjtObj.mjOBJ_GEOM, g) for g in spec.finger_geoms)
        self._open_set = frozenset(self._open_ids)
        self._closed = {g: (int(model.geom_contype[g]), int(model.geom_conaffinity[g])) for g in self._open_ids}
        self._tip_xz = data.site_xpos[self._site, ::2]  # a view of (x, z)
        self._bar_xz: dict[str, np.ndarray] = {}
        self._bar_geom: dict[str, int] = {}
        self._equality: dict[str, int] = {}
        self._tendon = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, spec.hook_tendon)
        mu1 = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, MU1_NUMERIC)
        self._mu1 = float(model.numeric_data[model.numeric_adr[mu1]]) if mu1 >= 0 else 0.0

    @property
    def tip_site_id(self) -> int:
        """The model's id of the hand's tip site (``spec.tip_site``)."""
        return self._site

    # -- opening -----------------------------------------------------------------------
    def open(self) -> None:
        """Open the hand: finger and forearm end make no contact (letting go of a bar)."""
        contype, conaffinity = self._m.geom_contype, self._m.geom_conaffinity
        for g in self._open_ids:
            contype[g] = 0
            conaffinity[g] = 0

    def close(self) -> None:
        """Close the hand: its geoms collide as in the model again."""
        contype, conaffinity = self._m.geom_contype, self._m.geom_conaffinity
        for g, (ct, ca) in self._closed.items():
            contype[g] = ct
            conaffinity[g] = ca

    @property
    def is_open(self) -> bool:
        """Whether the hand is open: its closing geoms collide with nothing."""
        return bool(self._m.geom_contype[self._open_ids[0]] == 0 and self._m.geom_conaffinity[self._open_ids[0]] == 0)

    # -- geometry ----------------------------------------------------------------------
    def tip_position(self) -> np.ndarray:
        """The tip site's (x, z) in m (a copy)."""
        return self._tip_xz.copy()

    def _bar(self, bar: str) -> np.ndarray:
        xz = self._bar_xz.get(bar)
        if xz is None:
            xz = self._d.xpos[_id(self._m, mujoco.mjtObj.mjOBJ_BODY, bar), ::2]
            self._bar_xz[bar] = xz
        return xz

    def distance_to(self, bar: str) -> float:
        """Distance (m) of the tip from ``bar``'s axis in the plane of motion (bars run along y)."""
        xz = self._bar_xz.get(bar)
        v = (self._bar(bar) if xz is None else xz) - self._tip_xz
        return math.sqrt(v.dot(v))

    def touching(self, bar: str, geoms: str = "open") -> bool:
        """Whether one of the hand's geoms is in MuJoCo's contact list with ``bar``'s geom:
        ``geoms`` "open" (finger and forearm, :attr:`HandSpec.open_geoms`) or "finger"."""
        if geoms not in ("open", "finger"):
            raise StateError(f"geoms must be 'open' or 'finger', got {geoms!r}")
        d = self._d
        if d.ncon == 0:
            return False
        bar_id = self._bar_geom.get(bar)
        if bar_id is None:
            bar_id = self._bar_geom[bar] = _id(self._m, mujoco.mjtObj.mjOBJ_GEOM, bar)
        mine = self._finger_ids if geoms == "finger" else self._open_set
        for g1, g2 in d.contact.geom.tolist():
            if (g1 == bar_id and g2 in mine) or (g2 == bar_id and g1 in mine):
                return True
        return False

    def released_from(self, bar: str) -> bool:
        """The hand rule's release: the tip farther than the release distance from ``bar``'s
        axis and none of the opened geoms touching it."""
        return self.distance_to(bar) > self.spec.release_distance_m and not self.touching(bar, "open")

    # -- grasping ----------------------------------------------------------------------
    def _eq(self, bar: str) -> int:
        i = self._equality.get(bar)
        if i is None:
            i = self._equality[bar] = _id(self._m, mujoco.mjtObj.mjOBJ_EQUALITY, grasp_equality(self.spec, bar))
        return i

    def grasp(self, bar: str) -> None:
        """Hold the tip on ``bar``'s axis (activate the grasp equality); the caller recomputes
        the state (mj_forward) before the next step."""
        held = self.holding
        if held is not None and held != bar:
            raise StateError(f"hand {self.spec.index} already holds {held}; release it first")
        self._d.eq_active[self._eq(bar)] = 1
        if self._tendon >= 0:
            self._m.tendon_damping[self._tendon] = self._mu1

    def release(self) -> None:
        """Deactivate every grasp equality of this hand that the model has (and its hook
        friction, on the free model)."""
        for bar in self._grasp_bars():
            self._d.eq_active[self._eq(bar)] = 0
        if self._tendon >= 0:
            self._m.tendon_damping[self._tendon] = 0.0

    def _grasp_bars(self) -> list[str]:
        prefix = grasp_equality(self.spec, "")
        out = []
        for i in range(self._m.neq):
            name = mujoco.mj_id2name(self._m, mujoco.mjtObj.mjOBJ_EQUALITY, i) or ""
            if name.startswith(prefix):
                out.append(name[len(prefix) :])
        return out

    @property
    def holding(self) -> str | None:
        """The bar the hand's grasp equality holds it on, or None."""
        for bar, i in self._equality.items():
            if self._d.eq_active[i]:
                return bar
        for bar in self._grasp_bars():
            if self._d.eq_active[self._eq(bar)]:
                return bar
        return None


__all__ = ["Hand"]
