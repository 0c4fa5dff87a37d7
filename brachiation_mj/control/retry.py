"""A swing controller that tries again: when the swing turns back without a grasp, hold a
swing shape, let the robot swing back and re-enter the plan on the way forward.

:class:`RetryController` wraps a plan-tracking controller (``voltage(t, q, qd)``, ``planned(t)``,
``reset()``, ``motor``: TVLQR) and counts the swing's attempts with the swing task's own rule
(:class:`brachiation_mj.suite.swing.AttemptCounter` on the theta1 it reads). In each attempt the
wrapped controller tracks the plan, its clock started at the attempt's entry. When the attempt
misses (the swing turned back: the hand overshot, stopped short, or a shove sent it back), the
hook stays on bar_pivot and the shoulders hold the plan's posture of the re-entry time
t_e = T - :data:`REENTRY_LEAD_S` by a PD (:data:`HOLD_KP`, :data:`HOLD_KD`; the torque inside the
motor's envelope, delivered by the current drive). The body, so shaped, swings back as one
pendulum (clear of bar_rear, which the plan's end posture held rigidly hits with the torso) and
forward again with about the swing's energy (the passive hook and the back-EMF-compensated drive
lose little); when on the forward swing theta1 reaches the plan's theta1(t_e), the wrapped
controller takes over again at plan time t_e and brings the hand onto bar_target.

**Pumping** (``pump_gain`` k_E > 0). The plain hold (k_E = 0) does little work on the passive
joint: energy lost to friction or a shove is not put back, so an attempt that enters short
misses again. With k_E the hold adds the energy term of the acrobot swing-up law (Spong) on
the shoulders,

    U_s = K_p (q_e,s - q_s) - K_d q_s' + k_E (E* - E) q_s',       E = T + V  (eq. 2-9's energy)

E* the nominal robot's energy (:func:`brachiation_mj.robot.dynamics.total_energy`, zero
potential at bar_pivot) at the plan's re-entry state. The shoulders' power U_s . q_s' is the
rate of change of E (less the hook friction), and the term makes it positive while E < E*
(negative above): the shoulders' motion, which the swing excites through the coupling, is
undamped by (E* - E) k_E and works the energy back toward E* over the back swing; the PD
terms keep the shape near q_e (clear of the bars). The torque stays inside the motor's
envelope. Measured figures: docs/benchmarks.md.
"""

from __future__ import annotations

import numpy as np

from brachiation_mj.checks import check_nonnegative, check_positive
from brachiation_mj.errors import ParameterError
from brachiation_mj.robot.dynamics import total_energy
from brachiation_mj.robot.motor import drive_voltage, torque_limits

#: How long before the plan's end (s) a retry re-enters the plan: the plan's posture then is
#: the shape the body holds while it swings back.
REENTRY_LEAD_S: float = 0.15
#: Shoulder stiffness (N m/rad) of the hold between attempts.
HOLD_KP: float = 3.0
#: Shoulder damping (N m s/rad) of the hold between attempts.
HOLD_KD: float = 0.3
#: Energy gain k_E (N m s / (rad J)) of the pumping hold (``tvlqr-pump``), tuned on the
#: protocol's pulse profiles of seed 1000 (k_E 0, 2, 3, 5, 10 tried).
PUMP_GAIN: float = 5.0


class RetryController:
    """``controller`` on its plan, trying again after a miss (module docstring)."""

    def __init__(
        self,
        controller,
        reentry_lead_s: float = REENTRY_LEAD_S,
        kp: float = HOLD_KP,
        kd: float = HOLD_KD,
        pump_gain: float = 0.0,
    ) -> None:
        from brachiation_mj.suite.swing import AttemptCounter

        self.controller = controller
        self.reentry_lead_s = check_positive("reentry_lead_s", reentry_lead_s)
        self.kp = check_nonnegative("kp", kp)
        self.kd = check_nonnegative("kd", kd)
        self.pump_gain = check_nonnegative("pump_gain", pump_gain)
        t_end = float(controller.trajectory.t[-1])
        if self.reentry_lead_s >= t_end:
            raise ParameterError(f"reentry_lead_s must be shorter than the plan ({t_end} s), got {reentry_lead_s!r}")
        self.reentry_time_s = t_end - self.reentry_lead_s
        q_e, qd_e, _ = controller.planned(self.reentry_time_s)
        self.reentry_posture = np.asarray(q_e, dtype=float).copy()
        self.target_energy_j = float(total_energy(q_e, qd_e, controller.trajectory.robot))
        self._counter = AttemptCounter()
        self.reset()

    @property
    def motor(self):
        """The wrapped controller's motor."""
        return self.controller.motor

    @property
    def attempt(self) -> int:
        """The current attempt (1-based), as the task counts it."""
        return self._counter.attempt

    @property
    def tracking(self) -> bool:
        """True while the wrapped controller tracks the plan (False while swinging back)."""
        return self._tracking

    def planned(self, t: float):
        """The plan at ``t`` (s) on the current attempt's clock."""
        return self.controller.planned(t - self._offset)

    def reset(self) -> None:
        """Start a new episode on the plan: the attempt counter back to zero, tracking, no time
        offset; and reset ``controller``."""
        self._counter.reset()
        self._tracking = True
        self._offset = 0.0
        self.controller.reset()

    def energy(self, q, qd) -> float:
        """The swing's energy E (J) at (q, qd) on the plan's (nominal) robot."""
        return float(total_energy(q, qd, self.controller.trajectory.robot))

    def hold_voltage(self, q, qd) -> np.ndarray:
        """Armature voltages (V) of the shoulders' PD toward :attr:`reentry_posture`, plus the
        pumping term k_E (E* - E) q_s' with ``pump_gain`` (module docstring)."""
        qd = np.asarray(qd, dtype=float)
        u = self.kp * (self.reentry_posture[1:] - np.asarray(q, dtype=float)[1:]) - self.kd * qd[1:]
        if self.pump_gain > 0.0:
            u = u + self.pump_gain * (self.target_energy_j - self.energy(q, qd)) * qd[1:]
        lo, hi = torque_limits(qd[1:], self.motor)
        return drive_voltage(np.clip(u, lo, hi), qd[1:], self.motor)

    def voltage(self, t: float, q, qd) -> np.ndarray:
        """Voltages (V) at ``t`` (s) for the read state (q, qd), paper order."""
        q = np.asarray(q, dtype=float)
        qd = np.asarray(qd, dtype=float)
        if self._counter.update(q[0]):
            self._tracking = False
        if not self._tracking and qd[0] > 0.0 and q[0] >= self.reentry_posture[0]:
            self._tracking = True
            self._offset = t - self.reentry_time_s
        if self._tracking:
            return self.controller.voltage(t - self._offset, q, qd)
        return self.hold_voltage(q, qd)


__all__ = ["HOLD_KD", "HOLD_KP", "PUMP_GAIN", "REENTRY_LEAD_S", "RetryController"]
