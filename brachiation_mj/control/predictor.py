"""A state predictor in front of a controller: the delayed measurement rolled forward to now.

When the state the controller reads is ``delay`` s old (a late bus, a slow encoder chain), the
commands it sends act on a robot that has moved on. :class:`DelayPredictor` keeps the commands
it sent over the last n = floor(delay / dt) control steps; at each step it sets its own copy of
the nominal model (the swing task's MJCF, contacts off: the swing must not touch a bar) to the
measured state and steps it n times under those commands (the armature voltages, the dcmotor
model's own response), then hands the predicted state to the wrapped controller at the current
time:

    x_hat(t) = Phi(x_meas(t - n dt); u(t - n dt), ..., u(t - dt)),   u(t) = controller(t, x_hat(t))

Before n commands have been sent the measurement is the start state (the robot was at rest in
it), rolled forward over the commands sent so far. With an exact model and an exact
measurement the prediction is the true state; model error and noise are left to the wrapped
controller's feedback. ``delay=0`` makes it the wrapped controller exactly.
"""

from __future__ import annotations

import collections
import math

import mujoco
import numpy as np

from brachiation_mj._checks import check_nonnegative, check_positive
from brachiation_mj.mjcf.conventions import JOINTS
from brachiation_mj.robot.params import DT


class DelayPredictor:
    """``controller`` (``voltage(t, q, qd)``, ``reset()``, paper order) behind a predictor of
    ``delay`` s at control steps of ``dt`` s (module docstring)."""

    def __init__(self, controller, delay: float, dt: float = DT) -> None:
        from brachiation_mj.suite.swing import get_model_and_assets

        self.controller = controller
        self.delay = check_nonnegative("delay", delay)
        self.dt = check_positive("dt", dt)
        self._steps = int(math.floor(self.delay / self.dt + 1e-9))
        self._model = mujoco.MjModel.from_xml_string(*get_model_and_assets())
        self._model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
        self._model.opt.timestep = self.dt
        self._data = mujoco.MjData(self._model)
        self._qa = [int(self._model.joint(n).qposadr[0]) for n in JOINTS]
        self._va = [int(self._model.joint(n).dofadr[0]) for n in JOINTS]
        self.reset()

    @property
    def steps(self) -> int:
        """The delay in whole control steps."""
        return self._steps

    @property
    def motor(self):
        """The wrapped controller's motor."""
        return self.controller.motor

    def planned(self, t: float):
        """The wrapped controller's plan at ``t`` (s)."""
        return self.controller.planned(t)

    def reset(self) -> None:
        self._sent: collections.deque = collections.deque(maxlen=max(1, self._steps))
        self.controller.reset()

    def predict(self, q, qd) -> tuple[np.ndarray, np.ndarray]:
        """The measured (q, qd) rolled forward over the commands sent since it was sampled."""
        n = min(self._steps, len(self._sent))
        if n == 0:
            return np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        m, d = self._model, self._data
        mujoco.mj_resetData(m, d)
        d.qpos[self._qa] = q
        d.qvel[self._va] = qd
        for u in list(self._sent)[-n:]:
            d.ctrl[:] = u
            mujoco.mj_step(m, d)
        return d.qpos[self._qa].copy(), d.qvel[self._va].copy()

    def voltage(self, t: float, q, qd) -> np.ndarray:
        """The wrapped controller's voltages (V) at ``t`` on the predicted state."""
        q_hat, qd_hat = self.predict(q, qd)
        volts = np.asarray(self.controller.voltage(t, q_hat, qd_hat), dtype=float)
        if self._steps:
            self._sent.append(np.clip(volts, -self.motor.rated_voltage, self.motor.rated_voltage))
        return volts


__all__ = ["DelayPredictor"]
