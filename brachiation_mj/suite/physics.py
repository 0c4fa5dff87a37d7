"""Physics of the brachiation domain: the dm_control ``Physics`` with named accessors.

Every accessor reads by name (joints in the paper's order, the hands' tip sites, the bars)
and returns a new array or a float (never a view the caller could write through); SI units,
radians. The hands are :class:`brachiation_mj.sim.hands.Hand` objects (:attr:`Physics.hand2`,
:attr:`Physics.hand1`) bound to the raw MuJoCo structs. :class:`LadderPhysics` is the same
Physics (its step, its diverging-step guard, its motors) on the ladder tasks' free model.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import mujoco
import numpy as np
from absl import logging
from dm_control import mujoco as dm_mujoco

from brachiation_mj.errors import StateError
from brachiation_mj.mjcf import free
from brachiation_mj.mjcf.conventions import BARS, COLLISION_GEOMS, JOINTS
from brachiation_mj.mjcf.hands import HAND1, HAND2
from brachiation_mj.sim.hands import Hand
from brachiation_mj.sim.sensing import DelayLine

#: The state a step saves and restores on divergence (mj_getState / mj_setState).
STATE_SPEC = mujoco.mjtState.mjSTATE_INTEGRATION
_RK4 = mujoco.mjtIntegrator.mjINT_RK4.value
#: MuJoCo's warning names (mjtWarning), by index of ``mjData.warning``.
WARNING_NAMES = list(mujoco.mjtWarning.__members__)
#: The message of a diverging step, worded as dm_control's own PhysicsError.
INVALID_PHYSICS_STATE = "Physics state is invalid. Warning(s) raised: {warning_names}"
_TARGET = "bar_target"


def check_action(action) -> list[float]:
    """An action of the tasks (two supply fractions, (shoulder2_motor, shoulder1_motor)) as a
    list of floats; StateError naming it if it is not two finite numbers. Not clipped here."""
    action = getattr(action, "continuous_actions", action)
    try:
        a = np.asarray(action, dtype=float)
    except (TypeError, ValueError) as exc:
        raise StateError(f"action must be 2 numbers, got {action!r}") from exc
    if a.shape != (2,):
        raise StateError(
            f"action must have shape (2,) (shoulder2_motor, shoulder1_motor), got shape {a.shape}: {action!r}"
        )
    values = a.tolist()
    if not all(map(math.isfinite, values)):
        raise StateError(f"action must be finite, got {values!r}")
    return values


def apply_action(action, physics: Physics, delay_line: DelayLine | None = None) -> None:
    """The tasks' ``before_step``: the checked action (:func:`check_action`), through the sensing
    delay's FIFO when there is one (clipped to [-1, 1] first), as the supply fractions of
    ``physics``' motors."""
    values = check_action(action)
    if delay_line is not None:
        values = delay_line(np.clip(values, -1.0, 1.0)).tolist()
    physics.set_supply_fractions(values)


class BarContact(NamedTuple):
    """A robot collision geom touching a bar; ``distance_m`` < 0 is penetration."""

    part: str
    bar: str
    distance_m: float


class Physics(dm_mujoco.Physics):
    """Physics of the brachiation robot with named accessors (paper order, SI units).

    A MuJoCo warning during :meth:`step` (a diverging simulation) does not raise: the state
    before the step is restored and :attr:`divergence` holds MuJoCo's message.
    """

    def _reload_from_data(self, data) -> None:
        super()._reload_from_data(data)
        m = self.model.ptr
        d = self.data.ptr
        self._bind_step_state(m, d)
        # Views for the accessors of the swing model, cached as those of _bind_step_state.
        self._joint_ids = np.array([m.joint(n).qposadr[0] for n in JOINTS], dtype=np.intp)
        self._dof_ids = np.array([m.joint(n).dofadr[0] for n in JOINTS], dtype=np.intp)
        self._hand_site = m.site(HAND2.tip_site).id
        self._geom_names = {m.geom(n).id: n for n in (*COLLISION_GEOMS, *BARS)}
        self._bar_set = frozenset(m.geom(n).id for n in BARS)
        self._velocity = np.empty(6)
        self._qpos, self._qvel = d.qpos, d.qvel
        self._hand_xz = d.site_xpos[self._hand_site, ::2]  # views of (x, z)
        self._target_xz = d.xpos[m.body(_TARGET).id, ::2]
        self._bar_xz = {n: d.xpos[m.body(n).id, ::2] for n in BARS}
        #: Link 2's hand (the one that lets go of bar_rear and catches bar_target).
        self.hand2 = Hand(HAND2, m, d)
        #: Link 1's hand (on bar_pivot throughout the paper's swing).
        self.hand1 = Hand(HAND1, m, d)

    def _bind_step_state(self, m: mujoco.MjModel, d: mujoco.MjData) -> None:
        """Cache what :meth:`step` and :meth:`set_supply_fractions` use, for any model.

        Raw MuJoCo structs and views of their arrays, for the per-step hot paths (dm_control's
        wrappers and named indexing cost microseconds per access); rebuilt whenever dm_control
        reloads the data."""
        self._m, self._d = m, d
        self._opt = m.opt  # a live reference: follows edits of the timestep
        self._saved_state = np.empty(mujoco.mj_stateSize(m, STATE_SPEC))
        self.divergence: str | None = None
        self._ctrl = d.ctrl
        self._ctrl_max = m.actuator_ctrlrange[:, 1]  # a view: follows edits of the model

    def reset(self, keyframe_id=None) -> None:
        """Reset the simulation (to keyframe ``keyframe_id`` if given) and clear :attr:`divergence`;
        on the free model no hand holds afterwards and no hook friction is left on
        (``mjcf.free.sync_hook_friction``)."""
        super().reset(keyframe_id)
        free.sync_hook_friction(self.model.ptr, self.data.ptr)
        self.divergence = None

    def step(self, nstep: int = 1) -> None:
        """Advance the simulation by ``nstep`` physics steps (one control step); a step that
        raises a MuJoCo warning is undone and recorded as the divergence (see the class docstring)."""
        # dm_control's Physics.step (legacy or not) with its check_invalid_state inlined: the
        # warning counters are compared after the step, and on a new warning the state saved
        # before it is restored (as the PhysicsError dm_control would raise was handled).
        m, d = self._m, self._d
        mujoco.mj_getState(m, d, self._saved_state, STATE_SPEC)
        warnings = self._warnings
        before = warnings.tolist()
        if self.legacy_step:
            if m.opt.integrator != _RK4:
                mujoco.mj_step2(m, d)
                if nstep > 1:
                    mujoco.mj_step(m, d, nstep - 1)
            else:
                mujoco.mj_step(m, d, nstep)
            mujoco.mj_step1(m, d)
        else:
            mujoco.mj_step(m, d, nstep)
        if warnings.tolist() != before:
            self._after_warning(before)

    def _after_warning(self, before: list) -> None:
        """Rare path of :meth:`step`: dm_control's check of the warning counters."""
        np.copyto(self._warnings_before, before)
        np.greater(self._warnings, self._warnings_before, out=self._new_warnings)
        if not any(self._new_warnings):
            return
        names = np.compress(self._new_warnings, WARNING_NAMES)
        message = INVALID_PHYSICS_STATE.format(warning_names=", ".join(names))
        if not self._warnings_cause_exception:
            logging.warn(message)
            return
        self.divergence = message
        mujoco.mj_setState(self._m, self._d, self._saved_state, STATE_SPEC)
        with self.suppress_physics_errors(), self.model.disable("actuation"):
            self.forward()

    # -- time ----------------------------------------------------------------------------
    def time(self) -> float:
        """Simulation time (s)."""
        return self._d.time

    def timestep(self) -> float:
        """The model's timestep (s)."""
        return self._opt.timestep

    # -- joints --------------------------------------------------------------------------
    def angles(self) -> np.ndarray:
        """Joint angles (theta1, theta2, theta3) in rad."""
        return self._qpos[self._joint_ids]

    def velocities(self) -> np.ndarray:
        """Joint angular velocities (theta1', theta2', theta3') in rad/s."""
        return self._qvel[self._dof_ids]

    def set_paper_state(self, q, qd=None) -> None:
        """Set joint angles and velocities from paper-order arrays (rad, rad/s)."""
        self._qpos[self._joint_ids] = q
        self._qvel[self._dof_ids] = 0.0 if qd is None else qd

    # -- actuation -----------------------------------------------------------------------
    def supply_voltage(self) -> np.ndarray:
        """Each actuator's largest control (V for dcmotors): the upper end of its ctrlrange."""
        return self._ctrl_max.copy()

    def set_supply_fractions(self, fractions) -> None:
        """data.ctrl = clip(fraction, -1, 1) * supply voltage, per actuator (paper order
        U2, U3); ``fractions``: finite Python floats, one per actuator (not checked here)."""
        # np.clip(a, -1, 1) * ctrlrange[:, 1] elementwise in Python floats (the same IEEE
        # operations without numpy's per-call overhead on two numbers)
        ctrl = self._ctrl
        for i, (v, vmax) in enumerate(zip(fractions, self._ctrl_max.tolist())):
            ctrl[i] = min(max(v, -1.0), 1.0) * vmax

    # -- link 2's hand -------------------------------------------------------------------
    def hand_position(self) -> np.ndarray:
        """hook2_tip's (x, z) in m."""
        return self._hand_xz.copy()

    def hand_to_target(self) -> np.ndarray:
        """Vector (x, z) in m from hook2_tip to bar_target's axis (the bars run along y)."""
        return self._target_xz - self._hand_xz

    def hand_to_bar(self, bar: str) -> np.ndarray:
        """Vector (x, z) in m from hook2_tip to the axis of ``bar``."""
        xz = self._bar_xz.get(bar)
        if xz is None:
            return self.named.data.xpos[bar][[0, 2]] - self._hand_xz
        return xz - self._hand_xz

    def hand_distance_to_target(self) -> float:
        """Distance (m) of hook2_tip from bar_target's axis in the plane of motion."""
        v = self._target_xz - self._hand_xz
        return math.sqrt(v.dot(v))  # np.linalg.norm's arithmetic, without its wrapper

    def hand_velocity(self) -> np.ndarray:
        """hook2_tip's linear velocity (x, z) in m/s."""
        mujoco.mj_objectVelocity(self._m, self._d, mujoco.mjtObj.mjOBJ_SITE, self._hand_site, self._velocity, 0)
        return self._velocity[3::2].copy()

    def hand_speed(self) -> float:
        """hook2_tip's speed (m/s) in the plane of motion."""
        v = self._velocity
        mujoco.mj_objectVelocity(self._m, self._d, mujoco.mjtObj.mjOBJ_SITE, self._hand_site, v, 0)
        v = v[3::2].copy()
        return math.sqrt(v.dot(v))  # np.linalg.norm's arithmetic, without its wrapper

    # -- contacts and grasp --------------------------------------------------------------
    def bar_contacts(self) -> tuple[BarContact, ...]:
        """Contacts between robot collision geoms and bars, from data.contact."""
        d = self._d
        if d.ncon == 0:
            return ()
        contact = d.contact
        bars, names = self._bar_set, self._geom_names
        out = []
        for (g1, g2), dist in zip(contact.geom.tolist(), contact.dist.tolist()):
            if g1 in bars:
                g1, g2 = g2, g1
            if g2 in bars and g1 in names:
                out.append(BarContact(names[g1], names[g2], dist))
        return tuple(out)

    def grasp_active(self) -> bool:
        """Whether link 2's hand is held on bar_target (its grasp equality is active)."""
        return self.hand2.holding == _TARGET

    def set_grasp(self, active: bool) -> None:
        """Grasp bar_target with link 2's hand (or let go) and recompute the state so the
        next step obeys it."""
        if active:
            self.hand2.grasp(_TARGET)
        else:
            self.hand2.release()
        self.forward()


class LadderPhysics(Physics):
    """The suite's Physics (its diverging-step guard) on the ladder's free model
    (:mod:`brachiation_mj.mjcf.free`): hand 1 on two slides, the three hinges unbounded."""

    def _reload_from_data(self, data) -> None:
        dm_mujoco.Physics._reload_from_data(self, data)  # not Physics': the swing model's names
        m, d = self.model.ptr, self.data.ptr
        self._bind_step_state(m, d)
        self._hinges = np.array(free.HINGE_DOFS)

    def angles(self) -> np.ndarray:
        """(theta1, theta2, theta3) in rad (the hinges are unbounded)."""
        return self._d.qpos[self._hinges[[0, 2, 1]]]

    def velocities(self) -> np.ndarray:
        """(theta1_dot, theta2_dot, theta3_dot) in rad/s."""
        return self._d.qvel[self._hinges[[0, 2, 1]]]

    def root(self) -> tuple[np.ndarray, np.ndarray]:
        """Hand 1's slides (x, z) in m and their rates in m/s."""
        return self._d.qpos[:2].copy(), self._d.qvel[:2].copy()


__all__ = ["BarContact", "LadderPhysics", "Physics", "STATE_SPEC"]
