"""Excitation: a multisine on both shoulders for the robot hanging from one bar, chosen for information.

Each motor gets a sum of ``n_freqs`` sines on its own frequencies (log-spaced in
[``f_min``, ``f_max``] Hz and interleaved between the two motors, so that their effects separate),
faded in over ``ramp`` s from 0 V. A candidate is one draw of phases (from ``seed``); its
amplitude is scaled so that, simulated on the prior plant, the commands stay within
``voltage_fraction`` of the supply and the motion within the limits: ``|theta1| <= max_theta1``,
``|theta3| <= max_theta3`` and link 2 within ``max_link2`` of link 1 (``|theta2 + theta3|``: its hand
stays clear of the pivot bar), with the armature current inside the drive's limit (the linear
motor law). Of ``candidates`` draws the one whose identification Jacobian (the prior, the
parameters ``names``, :func:`brachiation_mj.sysid.identifiability.jacobian`) has the smallest
condition number (columns normalized) is kept.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from brachiation_mj.checks import check_int, check_positive, check_seed, report
from brachiation_mj.errors import ParameterError
from brachiation_mj.mjcf.conventions import to_paper
from brachiation_mj.sysid.identification import IdentifyConfig, Problem, prepare, rollout
from brachiation_mj.sysid.log import Log
from brachiation_mj.sysid.plant import Plant, armature_currents, check_names
from brachiation_mj.sysid.schedule import Schedule

#: Parameters an excitation is chosen for by default (the masses come from a scale).
INFORMATION_PARAMETERS: tuple[str, ...] = ("a1", "a2", "a3", "I1", "I2", "I3", "mu1", "R2", "Kt2", "R3", "Kt3", "delay")


@dataclasses.dataclass(frozen=True)
class ExcitationConfig:
    """An excitation's design (see the module docstring; angles in rad, frequencies in Hz)."""

    duration: float = 20.0
    f_min: float = 0.3
    f_max: float = 3.0
    n_freqs: int = 6
    voltage_fraction: float = 0.8
    ramp: float = 0.5
    candidates: int = 6
    seed: int = 0
    max_theta1: float = math.radians(40.0)
    max_theta3: float = math.radians(60.0)
    max_link2: float = math.radians(120.0)
    names: tuple[str, ...] = INFORMATION_PARAMETERS

    def __post_init__(self) -> None:
        for name in ("duration", "f_min", "f_max", "ramp", "max_theta1", "max_theta3", "max_link2"):
            check_positive(name, getattr(self, name))
        if self.f_max <= self.f_min:
            raise ParameterError(f"f_max={self.f_max!r} Hz must exceed f_min={self.f_min!r} Hz")
        check_int("n_freqs", self.n_freqs, low=1)
        check_int("candidates", self.candidates, low=1)
        check_seed("seed", self.seed)
        if not 0.0 < self.voltage_fraction <= 1.0:
            raise ParameterError(f"voltage_fraction must be in (0, 1] (of the supply), got {self.voltage_fraction!r}")
        if self.ramp >= self.duration:
            raise ParameterError(f"ramp={self.ramp!r} s must be shorter than duration={self.duration!r} s")
        check_names(self.names)


def multisine(config: ExcitationConfig, phases: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(times, unit-peak voltage shapes (n, 2)) for ``phases`` (2, n_freqs)."""
    t = np.arange(int(round(config.duration / dt)) + 1) * dt
    freqs = np.geomspace(config.f_min, config.f_max, 2 * config.n_freqs).reshape(config.n_freqs, 2).T
    shape = np.zeros((t.size, 2))
    for j in range(2):
        shape[:, j] = np.sin(2 * np.pi * freqs[j][None, :] * t[:, None] + phases[j][None, :]).sum(axis=1)
    x = np.clip(t / config.ramp, 0.0, 1.0)
    shape *= (x * x * (3 - 2 * x))[:, None]
    shape /= np.max(np.abs(shape), axis=0, keepdims=True)
    return t, shape


def _excess(plant: Plant, schedule: Schedule, config: ExcitationConfig) -> float:
    """Largest ratio of the motion (and current) to its limit, simulated on ``plant``."""
    log = Log(schedule.time, None, np.zeros(schedule.time.size), np.zeros(schedule.time.size), schedule.voltage)
    model = plant.model(contacts=False)
    seq = prepare(log, float(model.opt.timestep))
    state = rollout(model, seq)
    theta = to_paper(state[:, 1 : 1 + model.nq])
    qvel = np.vstack([np.zeros((1, model.nv)), state[:, 1 + model.nq : 1 + model.nq + model.nv]])
    i = armature_currents(model, seq.grid_voltage, qvel)
    i_lim = np.array([m.stall_current for m in plant.motors])
    return max(
        np.max(np.abs(theta[:, 0])) / config.max_theta1,
        np.max(np.abs(theta[:, 2])) / config.max_theta3,
        np.max(np.abs(theta[:, 1] + theta[:, 2])) / config.max_link2,
        float(np.max(np.abs(i) / i_lim)) / 0.95,
    )


def scaled_schedule(plant: Plant, config: ExcitationConfig, phases: np.ndarray) -> Schedule:
    """The candidate of ``phases`` at the largest amplitude within the limits (up to the voltage
    fraction), found by shrinking until the simulated motion fits."""
    dt = float(plant.spec(contacts=False).option.timestep)
    t, shape = multisine(config, phases, dt)
    supply = min(m.rated_voltage for m in plant.motors)
    amp = config.voltage_fraction * supply
    for _ in range(30):
        schedule = Schedule(t, amp * shape)
        ratio = _excess(plant, schedule, config)
        if ratio <= 1.0:
            return schedule
        amp *= min(0.95, 0.97 / ratio)
    raise ParameterError("no amplitude keeps the excitation within the limits")


def condition_number(plant: Plant, schedule: Schedule, names) -> float:
    """Condition number of the column-normalized identification Jacobian of ``names`` for a noise-free
    log of ``schedule`` on ``plant`` (with hook angle and currents)."""
    from brachiation_mj.sysid.identifiability import jacobian
    from brachiation_mj.sysid.recording import RecordConfig, record

    log = record(plant, schedule, RecordConfig())
    problem = Problem([log], plant, names, IdentifyConfig())
    J = jacobian(problem, problem.params.as_vector())
    Jn = J / np.linalg.norm(J, axis=0)
    s = np.linalg.svd(Jn, compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > 0 else math.inf


@dataclasses.dataclass(frozen=True)
class Excitation:
    """The chosen schedule, its Jacobian's condition number and those of every candidate."""

    schedule: Schedule
    condition: float
    conditions: tuple[float, ...]


def design(plant: Plant, config: ExcitationConfig = ExcitationConfig(), progress=None) -> Excitation:
    """The most informative of ``config.candidates`` multisines for ``plant`` (see the module docstring)."""
    rng = np.random.default_rng(config.seed)
    best, conds = None, []
    for k in range(config.candidates):
        report(progress, k, config.candidates, "candidates")
        phases = rng.uniform(0.0, 2 * np.pi, (2, config.n_freqs))
        schedule = scaled_schedule(plant, config, phases)
        cond = condition_number(plant, schedule, config.names)
        conds.append(cond)
        if best is None or cond < best[1]:
            best = (schedule, cond)
    report(progress, config.candidates, config.candidates, "candidates")
    assert best is not None  # candidates >= 1 (ExcitationConfig)
    schedule, cond = best
    meta = {
        "source": "brachiation_mj excite",
        "condition_number": f"{cond:.6g}",
        "seed": str(config.seed),
        "frequencies_hz": f"{config.f_min:g}..{config.f_max:g} x {config.n_freqs} per motor",
    }
    return Excitation(Schedule(schedule.time, schedule.voltage, meta), cond, tuple(conds))


__all__ = [
    "INFORMATION_PARAMETERS",
    "Excitation",
    "ExcitationConfig",
    "condition_number",
    "design",
    "multisine",
    "scaled_schedule",
]
