"""What one episode of the protocol perturbs: a :class:`Perturbation` and its torque pulses.

A perturbation holds one level of each criterion (the protocol sets one, the rest at their
zero level: :meth:`Perturbation.is_nominal`):

- ``parameter``/``value``: one model parameter changed in the simulated robot (the controller
  keeps the nominal one): ``<body>.<quantity>`` times ``value``, or the hook friction
  ``hook.friction`` = ``value`` N m s;
- ``velocity_noise`` (rad/s): Gaussian noise, this sigma, on each joint rate the controller
  reads, drawn anew every control step;
- ``torque_noise`` (N m): Gaussian noise on each motor torque (U2, U3), every step;
- ``response`` k: the torque the motor applies follows the desired one as
  tau_t = tau_{t-1} + k (tau_des - tau_{t-1}) (tau_0 = 0, the benchmark's);
- ``delay`` (s): the controller reads the state of ``floor(delay / dt)`` control steps ago (the
  start state before the episode had that many);
- ``pulses``: a :class:`PulseProfile`, joint torques added to the dynamics outside the motors.

Random draws come from one generator seeded by ``seed``: the pulse profile is drawn once
(:func:`random_profile`), the noises per step (velocities first, then torques).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from brachiation_mj.checks import check_choice, check_int, check_number, check_seed
from brachiation_mj.errors import ParameterError
from brachiation_mj.studies.realaigym.criteria import (
    PARAMETERS,
    PULSE_AMPLITUDE_NM,
    PULSE_GAP_SHARE,
    PULSE_WIDTH_S,
    PULSES_PER_JOINT,
)

#: Joints the pulses act on, in the paper's order (theta1 the passive hook, theta2, theta3).
PULSE_JOINTS: int = 3


@dataclasses.dataclass(frozen=True)
class PulseProfile:
    """Gaussian torque pulses, (joints, pulses) arrays: ``centres_s`` (s), ``widths_s`` (the
    Gaussian's sigma, s), ``amplitudes_nm`` (N m, signed). Joint j's torque at time t is
    sum_i A_ji exp(-(t - mu_ji)^2 / (2 sigma_ji^2))."""

    centres_s: np.ndarray
    widths_s: np.ndarray
    amplitudes_nm: np.ndarray

    def __post_init__(self) -> None:
        arrays = [np.asarray(a, dtype=float) for a in (self.centres_s, self.widths_s, self.amplitudes_nm)]
        shape = arrays[0].shape
        if len(shape) != 2 or shape[0] != PULSE_JOINTS or any(a.shape != shape for a in arrays):
            raise ParameterError(f"pulse arrays must all be ({PULSE_JOINTS}, n), got {[a.shape for a in arrays]}")
        if not all(np.all(np.isfinite(a)) for a in arrays):
            raise ParameterError("pulse centres, widths and amplitudes must be finite")
        if np.any(arrays[1] <= 0):
            raise ParameterError(f"pulse widths must be > 0 s, got {arrays[1].tolist()}")
        for name, a in zip(("centres_s", "widths_s", "amplitudes_nm"), arrays):
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    def torque(self, t: float) -> np.ndarray:
        """The joints' pulse torques (N m, paper order) at time ``t`` (s)."""
        z = (t - self.centres_s) / self.widths_s
        return np.sum(self.amplitudes_nm * np.exp(-0.5 * z * z), axis=1)

    def impulse(self) -> np.ndarray:
        """Each joint's total impulse (N m s): sum A sigma sqrt(2 pi) (over all time)."""
        return np.sum(self.amplitudes_nm * self.widths_s, axis=1) * math.sqrt(2.0 * math.pi)

    def to_dict(self) -> dict:
        """The pulses as lists: centres (s), widths (s) and amplitudes (N m)."""
        return {
            "centres_s": self.centres_s.tolist(),
            "widths_s": self.widths_s.tolist(),
            "amplitudes_nm": self.amplitudes_nm.tolist(),
        }


def random_profile(
    rng: np.random.Generator,
    window_s: float,
    per_joint: int = PULSES_PER_JOINT,
    widths_s: tuple[float, float] = PULSE_WIDTH_S,
    amplitudes_nm: tuple[float, float] = PULSE_AMPLITUDE_NM,
) -> PulseProfile:
    """The benchmark's random profile over ``[0, window_s]``: n = joints x ``per_joint`` centres
    in sequence, each at least g = :data:`PULSE_GAP_SHARE` x window after the last (plus a
    uniform share of the slack (window - (n + 1) g) / n), shuffled over the joints; widths
    uniform in ``widths_s``; amplitudes of random sign, magnitude uniform in ``amplitudes_nm``."""
    window_s = check_number("pulse window", window_s, low=0.0, low_open=True)
    per_joint = check_int("pulses per joint", per_joint, low=1)
    lo_w, hi_w = (check_number("pulse width", w, low=0.0, low_open=True) for w in widths_s)
    lo_a, hi_a = (check_number("pulse amplitude", a, low=0.0) for a in amplitudes_nm)
    if hi_w < lo_w or hi_a < lo_a:
        raise ParameterError(f"pulse ranges must be (low, high), got widths {widths_s!r}, amplitudes {amplitudes_nm!r}")
    n = PULSE_JOINTS * per_joint
    gap = PULSE_GAP_SHARE * window_s
    slack = (window_s - (n + 1) * gap) / n
    if slack < 0:
        raise ParameterError(f"{n} pulses do not fit in a window of {window_s!r} s")
    mu = np.cumsum(gap + rng.random(n) * slack)
    rng.shuffle(mu)
    mu = mu.reshape(PULSE_JOINTS, per_joint)
    sigma = lo_w + rng.random((PULSE_JOINTS, per_joint)) * (hi_w - lo_w)
    span = hi_a - lo_a
    amp = rng.uniform(-span, span, (PULSE_JOINTS, per_joint))
    amp += lo_a * np.sign(amp)
    return PulseProfile(mu, sigma, amp)


@dataclasses.dataclass(frozen=True)
class Perturbation:
    """One episode's perturbation (module docstring); the defaults are the nominal episode."""

    parameter: str | None = None
    value: float = 1.0
    velocity_noise: float = 0.0
    torque_noise: float = 0.0
    response: float = 1.0
    delay: float = 0.0
    pulses: PulseProfile | None = None
    seed: int = 0

    def __post_init__(self) -> None:
        if self.parameter is not None:
            check_choice("model parameter", self.parameter, PARAMETERS)
            object.__setattr__(
                self,
                "value",
                check_number(
                    f"{self.parameter} value", self.value, low=0.0, low_open=self.parameter != "hook.friction"
                ),
            )
        for name in ("velocity_noise", "torque_noise", "delay"):
            object.__setattr__(self, name, check_number(name, getattr(self, name), low=0.0))
        object.__setattr__(self, "response", check_number("response", self.response, low=0.0, low_open=True))
        if self.pulses is not None and not isinstance(self.pulses, PulseProfile):
            raise ParameterError(f"pulses must be a PulseProfile or None, got {self.pulses!r}")
        check_seed("seed", self.seed)

    def is_nominal(self) -> bool:
        """True when nothing is perturbed (the episode is the nominal one)."""
        return (
            self.parameter is None
            and self.velocity_noise == 0
            and self.torque_noise == 0
            and self.response == 1
            and self.delay == 0
            and self.pulses is None
        )

    def to_dict(self) -> dict:
        """The perturbation as JSON-ready values (its pulses as :meth:`PulseProfile.to_dict`)."""
        d = dataclasses.asdict(self)
        d["pulses"] = None if self.pulses is None else self.pulses.to_dict()
        return d


__all__ = ["PULSE_JOINTS", "Perturbation", "PulseProfile", "random_profile"]
