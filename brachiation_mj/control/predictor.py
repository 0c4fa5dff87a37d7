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

**An unknown delay** (``delay=None``) is estimated from the log of commands and measurements:
for each candidate n = 0 .. floor(``max_delay`` / dt) the measurement m_k is predicted from
m_{k-1} stepped under the command sent n + 1 steps before it (m_{k-1} unchanged when there was
none: the robot at rest before the first command), and the squared errors (angles in rad,
rates times dt) are summed; the estimate is the candidate of least sum (the smallest among
ties), updated over the first :data:`ESTIMATION_STEPS` steps and then kept.
"""

from __future__ import annotations

import collections
import math

import mujoco
import numpy as np

from brachiation_mj.checks import check_nonnegative, check_positive
from brachiation_mj.mjcf.conventions import JOINTS
from brachiation_mj.robot.params import DT

#: Control steps over which an unknown delay is estimated (0.1 s at DT).
ESTIMATION_STEPS: int = 50
#: The largest delay (s) an unknown delay is looked for up to.
MAX_DELAY: float = 0.04


class DelayPredictor:
    """``controller`` (``voltage(t, q, qd)``, ``reset()``, paper order) behind a predictor of
    ``delay`` s at control steps of ``dt`` s (module docstring)."""

    def __init__(self, controller, delay: float | None, dt: float = DT, max_delay: float = MAX_DELAY) -> None:
        from brachiation_mj.suite.swing import get_model_and_assets

        self.controller = controller
        self.dt = check_positive("dt", dt)
        self.estimated = delay is None
        self.delay = check_nonnegative("max_delay" if delay is None else "delay", max_delay if delay is None else delay)
        self._max_steps = int(math.floor(self.delay / self.dt + 1e-9))
        self._steps = 0 if self.estimated else self._max_steps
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
        """Start a new episode: forget the commands sent and the prediction errors (an estimated
        delay starts again from 0 steps), and reset ``controller``."""
        self._sent: collections.deque = collections.deque(maxlen=max(1, self._max_steps + 1))
        self._errors = np.zeros(self._max_steps + 1)
        self._last: tuple[np.ndarray, np.ndarray] | None = None
        self._calls = 0
        if self.estimated:
            self._steps = 0
        self.controller.reset()

    def _step_from(self, q, qd, commands) -> tuple[np.ndarray, np.ndarray]:
        m, d = self._model, self._data
        mujoco.mj_resetData(m, d)
        d.qpos[self._qa] = q
        d.qvel[self._va] = qd
        for u in commands:
            d.ctrl[:] = u
            mujoco.mj_step(m, d)
        return d.qpos[self._qa].copy(), d.qvel[self._va].copy()

    def _estimate(self, q: np.ndarray, qd: np.ndarray) -> None:
        """Add this measurement's one-step errors to each candidate's sum; update the estimate."""
        assert self._last is not None  # called from the second measurement on
        q_prev, qd_prev = self._last
        sent = list(self._sent)
        for n in range(self._max_steps + 1):
            j = len(sent) - 1 - n  # the command sent n + 1 steps before this measurement
            if j < 0:
                pq, pqd = q_prev, qd_prev
            else:
                pq, pqd = self._step_from(q_prev, qd_prev, [sent[j]])
            self._errors[n] += float(np.sum((pq - q) ** 2) + self.dt**2 * np.sum((pqd - qd) ** 2))
        self._steps = int(np.argmin(self._errors))

    def predict(self, q, qd) -> tuple[np.ndarray, np.ndarray]:
        """The measured (q, qd) rolled forward over the commands sent since it was sampled."""
        n = min(self._steps, len(self._sent))
        if n == 0:
            return np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        return self._step_from(q, qd, list(self._sent)[-n:])

    def voltage(self, t: float, q, qd) -> np.ndarray:
        """The wrapped controller's voltages (V) at ``t`` on the predicted state."""
        q = np.asarray(q, dtype=float)
        qd = np.asarray(qd, dtype=float)
        if self.estimated and self._last is not None and self._calls <= ESTIMATION_STEPS:
            self._estimate(q, qd)
        self._last = (q, qd)
        self._calls += 1
        q_hat, qd_hat = self.predict(q, qd)
        volts = np.asarray(self.controller.voltage(t, q_hat, qd_hat), dtype=float)
        if self._max_steps:
            self._sent.append(np.clip(volts, -self.motor.rated_voltage, self.motor.rated_voltage))
        return volts


__all__ = ["DelayPredictor", "ESTIMATION_STEPS", "MAX_DELAY"]
