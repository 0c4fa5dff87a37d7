"""The policy side of a real robot: joint encoders, velocity estimation, actuation delay.

:class:`SensedPolicy` wraps a controller (``voltage(t, q, qd)``, paper order, as
:class:`~brachiation_mj.control.tracking.TrackingController` and
:class:`~brachiation_mj.control.tvlqr.TVLQRController`) into a dm_env policy that never sees
the true state:

- **Encoders**: ``counts`` per revolution at the joint; the angle read is
  round(theta / r) r with r = 2 pi / counts. ``counts=0`` switches sensing off: the
  controller gets the true angles and velocities, as ``suite.reference.ReferencePolicy``.
- **Velocities** are estimated from the read angles: the difference of successive readings
  over the control step, low-pass filtered with time constant :data:`VELOCITY_FILTER_TAU`.
  The quantization step r / dt (1.6 rad/s at 2000 counts and 2 ms) is far too coarse to use
  raw; filtering the raw reading would lag the swing's own motion, so with a plan (the
  controller's ``planned(t)``) the filter runs on the deviation from the plan -- slow -- and
  the estimate is the planned rate plus the filtered deviation rate (a common trick for
  tracking; the controller still sees only encoder readings).
- **Delay**: ``delay`` seconds from the sample to the voltage reaching the motor: a FIFO of
  the commands; a delay that is not a multiple of the control step applies, over each step,
  the time-weighted mix of the two commands live during it (their average voltage). Before
  the first command has arrived the motor gets the first command (the controller was holding
  the start posture before the hand let go).

The command is a supply fraction (volts / rated voltage clipped to [-1, 1]), as
``suite.reference.ReferencePolicy``.
"""

from __future__ import annotations

import collections
import math

import dm_env
import numpy as np

from brachiation_mj.checks import check_nonnegative, check_positive
from brachiation_mj.errors import ParameterError
from brachiation_mj.robot.params import DT

#: Time constant (s) of the velocity estimate's low-pass filter.
VELOCITY_FILTER_TAU: float = 0.008


class Encoder:
    """Quantized angles and filtered velocity estimates from them (see the module docstring)."""

    def __init__(self, counts: int = 0, dt: float = DT, tau: float = VELOCITY_FILTER_TAU, planned=None) -> None:
        if isinstance(counts, bool) or not isinstance(counts, (int, np.integer)) or counts < 0:
            raise ParameterError(f"counts must be an integer >= 0 (per revolution), got {counts!r}")
        self.counts = int(counts)
        self.dt = check_positive("dt", dt)
        self.tau = check_nonnegative("tau", tau)
        self.resolution_rad = 2.0 * math.pi / self.counts if self.counts else 0.0
        self._alpha = math.exp(-self.dt / self.tau) if self.tau > 0 else 0.0
        self._planned = planned
        self.reset()

    @property
    def alpha(self) -> float:
        """The velocity filter's coefficient per step, exp(-dt / tau) (0 without a filter)."""
        return self._alpha

    @property
    def planned(self):
        """The plan the velocity estimate is relative to (``planned(t) -> (q, qd, u)``), or None."""
        return self._planned

    def reset(self) -> None:
        """Forget the previous reading and the filtered rates (a new episode)."""
        self._prev: np.ndarray | None = None
        self._rate = np.zeros(3)

    def read(self, q) -> np.ndarray:
        """Encoder reading (rad) of true angles ``q``."""
        q = np.asarray(q, dtype=float)
        if not self.counts:
            return q.copy()
        r = self.resolution_rad
        return np.round(q / r) * r

    def __call__(self, t: float, q_true) -> tuple[np.ndarray, np.ndarray]:
        """(angles read, velocity estimate) at time ``t`` (s) from the true angles."""
        return self.estimate(t, self.read(q_true))

    def estimate(self, t: float, q) -> tuple[np.ndarray, np.ndarray]:
        """(``q``, velocity estimate) at time ``t`` (s) from angles already read (e.g. readings
        mapped into a controller's view)."""
        q = np.asarray(q, dtype=float)
        if self._planned is not None:
            q_ref, qd_ref, _ = self._planned(t)
        else:
            q_ref, qd_ref = np.zeros(3), np.zeros(3)
        dev = q - q_ref
        if self._prev is not None:
            raw = (dev - self._prev) / self.dt
            self._rate = self._alpha * self._rate + (1.0 - self._alpha) * raw
        self._prev = dev
        return q, qd_ref + self._rate


class DelayLine:
    """Commands in, the command live at the motor out: ``delay`` s at control steps of ``dt`` s
    (see the module docstring: a FIFO, fractional delays mixed by time; before the first
    command has arrived, the first command)."""

    def __init__(self, delay: float = 0.0, dt: float = DT) -> None:
        self.delay = check_nonnegative("delay", delay)
        self.dt = check_positive("dt", dt)
        steps = self.delay / self.dt
        self._whole = int(math.floor(steps + 1e-9))
        self._frac = max(0.0, steps - self._whole)
        if self._frac < 1e-9:
            self._frac = 0.0
        self.reset()

    @property
    def steps(self) -> tuple[int, float]:
        """The delay in control steps: (whole steps, the fraction of one more)."""
        return self._whole, self._frac

    def reset(self) -> None:
        """Empty the FIFO: the next command is delayed from a clean start."""
        self._fifo: collections.deque | None = None

    def __call__(self, command) -> np.ndarray:
        command = np.array(command, dtype=float, copy=True)
        if not self.delay:
            return command
        if self._fifo is None:
            self._fifo = collections.deque([command] * (self._whole + 2), maxlen=self._whole + 2)
        self._fifo.append(command)
        # fifo[-1] is now, fifo[-1 - n] was commanded n steps ago
        live = self._fifo[-1 - self._whole]
        if self._frac:
            live = (1.0 - self._frac) * live + self._frac * self._fifo[-2 - self._whole]
        return np.array(live, copy=True)


class SensedPolicy:
    """TimeStep -> action through encoders, a velocity estimate and an actuation delay."""

    def __init__(
        self,
        physics,
        controller,
        counts: int = 0,
        delay: float = 0.0,
        control_timestep: float = DT,
        tau: float = VELOCITY_FILTER_TAU,
        plan_relative: bool = True,
        supply: float | None = None,
    ) -> None:
        self._physics = physics
        self.controller = controller
        if supply is None:
            supply = controller.motor.rated_voltage
        self._supply = check_positive("supply", supply)
        self.delay = check_nonnegative("delay", delay)
        dt = check_positive("control_timestep", control_timestep)
        planned = getattr(controller, "planned", None) if plan_relative else None
        self.encoder = Encoder(counts, dt, tau, planned)
        self.delay_line = DelayLine(self.delay, dt)
        self.reset()

    @property
    def supply(self) -> float:
        """The supply voltage (V) the command is a fraction of."""
        return self._supply

    def reset(self) -> None:
        """Start a new episode: reset the encoder, the controller and the delay line."""
        self.encoder.reset()
        self.controller.reset()
        self.delay_line.reset()

    def __call__(self, time_step: dm_env.TimeStep) -> np.ndarray:
        if time_step.first():
            self.reset()
        p = self._physics
        t = float(p.time())
        if self.encoder.counts:
            q, qd = self.encoder(t, p.angles())
        else:
            q, qd = p.angles(), p.velocities()
        volts = np.asarray(self.controller.voltage(t, q, qd), dtype=float)
        return self.delay_line(np.clip(volts / self._supply, -1.0, 1.0))


__all__ = ["DelayLine", "Encoder", "SensedPolicy", "VELOCITY_FILTER_TAU"]
