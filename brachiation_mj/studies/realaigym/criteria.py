"""The six criteria of the RealAIGym robustness protocol, stated for this robot.

The benchmark (its leaderboard's ``robustness_v2``: acrobot and pendubot, one 6 N m motor,
dt = 2 ms, a 10 s episode) varies one thing at a time; each criterion below is its
definition with the benchmark's numbers scaled to this robot as stated:

==============  ============================================  ===============================
criterion       benchmark                                     here
==============  ============================================  ===============================
``model``       each parameter alone, 0.75-1.25 x nominal,    each body's (arm1, joint_lump,
                21 values (m1 r1, I1, m2 r2, m2, I2;          torso, arm2) mass, COM distance
                friction -0.1..0.1 N m s)                     and inertia 0.75-1.25 x, 21
                                                              values; hook friction 0..0.02
                                                              N m s (the realistic scenario's
                                                              range), 21 values
``velocity``    Gaussian noise on the measured velocities,    the same, sigma 0..0.5 rad/s on
                sigma 0..0.5 rad/s, 21 levels x 10            the three joint rates
                repetitions; a level passes when more         (a sensor's noise: not scaled)
                than half its episodes succeed
``torque``      Gaussian noise on the motor torques, sigma    sigma 0..1.1 s N m on U2, U3
                0..1.1 N m, 21 levels x 10 repetitions        (s: the torque scale below)
``response``    tau_t = tau_{t-1} + k (tau_des - tau_{t-1})   the same on U2, U3 (unitless,
                k 0.1..2, 21 levels                           not scaled)
``delay``       the measured state delayed 0..40 ms, 21       the same (dt is 2 ms here too:
                levels                                        level i is i control steps)
``pulses``      50 profiles of Gaussian torque pulses, 3      50 profiles, 2 pulses on each
                per joint (6), widths sigma 0.05-0.1 s,       of the 3 joints (6), widths
                amplitudes 0.5-5 N m (random sign), centres   0.05-0.1 s (a shove's duration:
                in sequence at least 1 s (1/10 of the         not scaled), amplitudes 0.5-5 s
                episode) apart                                N m; centres over the planned
                                                              swing [0, T] at least T/10 apart
==============  ============================================  ===============================

**Torque scale** s = :data:`TORQUE_SCALE` = our stall torque (1.784 N m at the joint, Table 3)
over the benchmark's torque limit (6 N m): 0.297. It scales every torque level (noise sigma,
pulse amplitudes): the same share of the motor's authority.

The pulses go on every joint, the passive hook included, as the benchmark puts them on its
passive joint: a shove of the body, not a motor fault. Scores: :mod:`.scoring`.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from brachiation_mj.checks import check_choice, check_choices, check_int, check_number
from brachiation_mj.errors import ParameterError
from brachiation_mj.robot.params import PAPER_MOTOR
from brachiation_mj.sim.scenario import BODIES

#: The benchmark robot's torque limit (N m): its one motor, acrobot and pendubot alike.
BENCHMARK_TORQUE_LIMIT: float = 6.0
#: Our torques over the benchmark's: stall torque (N m, joint side) / 6 N m.
TORQUE_SCALE: float = PAPER_MOTOR.stall_torque / BENCHMARK_TORQUE_LIMIT
#: Levels (values) per criterion, as the benchmark's N_var.
LEVELS: int = 21
#: Episodes per noise level (the benchmark's ``repetitions``).
NOISE_REPETITIONS: int = 10
#: A noise level passes when the share of its episodes that succeed is more than this.
PASS_SHARE: float = 0.5
#: Random pulse profiles (the benchmark's ``perturbation_repetitions``).
PULSE_PROFILES: int = 50
#: Pulses per joint and profile (the benchmark's six per profile over our three joints).
PULSES_PER_JOINT: int = 2
#: Pulse widths, the Gaussian's sigma (s).
PULSE_WIDTH_S: tuple[float, float] = (0.05, 0.1)
#: Pulse amplitudes (N m): the benchmark's 0.5-5 N m times :data:`TORQUE_SCALE`.
PULSE_AMPLITUDE_NM: tuple[float, float] = (0.5 * TORQUE_SCALE, 5.0 * TORQUE_SCALE)
#: Least gap between successive pulse centres, as a share of the pulse window (1 s of 10 s).
PULSE_GAP_SHARE: float = 0.1
#: Relative range of the inertial parameters.
MODEL_RANGE: tuple[float, float] = (0.75, 1.25)
#: Hook friction range (N m s).
FRICTION_RANGE_NMS: tuple[float, float] = (0.0, 0.02)
#: Inertial quantities per body, as the scenario's Draw orders them.
QUANTITIES: tuple[str, ...] = ("mass", "com", "inertia")
#: The model parameters, one at a time: "<body>.<quantity>" and the hook friction.
PARAMETERS: tuple[str, ...] = tuple(f"{b}.{q}" for b in BODIES for q in QUANTITIES) + ("hook.friction",)
#: Criterion names, in the leaderboard's order.
CRITERIA: tuple[str, ...] = ("model", "velocity", "torque", "response", "delay", "pulses")


def check_levels(name: str, values) -> tuple[float, ...]:
    """``values`` as a non-empty tuple of finite numbers >= 0, else ParameterError naming
    ``name`` and the bad value."""
    try:
        vals = tuple(values)
    except TypeError:
        raise ParameterError(f"{name} must be a sequence of numbers, got {values!r}") from None
    if not vals:
        raise ParameterError(f"{name} is empty: give at least one level")
    return tuple(check_number(f"{name} level", v, low=0.0) for v in vals)


@dataclasses.dataclass(frozen=True)
class Criterion:
    """One criterion: its name, the values it sweeps (``levels``; for ``model`` the factor or,
    for the friction, N m s per parameter in :attr:`parameters`; for ``pulses`` one entry per
    profile, the profile's index), the episodes per value and what each value means."""

    name: str
    levels: tuple[float, ...]
    repetitions: int = 1
    unit: str = ""
    parameters: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        check_choice("criterion", self.name, CRITERIA)
        object.__setattr__(self, "levels", check_levels(f"{self.name} levels", self.levels))
        check_int(f"{self.name} repetitions", self.repetitions, low=1)
        for p in self.parameters:
            check_choice("model parameter", p, PARAMETERS)

    @property
    def episodes(self) -> int:
        """Episodes this criterion plays."""
        return len(self.levels) * self.repetitions * max(1, len(self.parameters))


def parameter_levels(parameter: str, n: int = LEVELS) -> tuple[float, ...]:
    """The ``n`` values of one model parameter: factors over :data:`MODEL_RANGE`, or the hook
    friction (N m s) over :data:`FRICTION_RANGE_NMS`."""
    check_choice("model parameter", parameter, PARAMETERS)
    n = check_int("levels", n, low=1)
    lo, hi = FRICTION_RANGE_NMS if parameter == "hook.friction" else MODEL_RANGE
    return tuple(float(v) for v in np.linspace(lo, hi, n))


def default_criteria(n: int = LEVELS) -> dict[str, Criterion]:
    """The protocol's criteria with ``n`` levels each (the benchmark: 21)."""
    n = check_int("levels", n, low=1)

    def lin(lo: float, hi: float) -> tuple[float, ...]:
        return tuple(float(v) for v in np.linspace(lo, hi, n))

    return {
        "model": Criterion("model", lin(0.0, 1.0), unit="share of the range", parameters=PARAMETERS),
        "velocity": Criterion("velocity", lin(0.0, 0.5), NOISE_REPETITIONS, "rad/s"),
        "torque": Criterion("torque", lin(0.0, 1.1 * TORQUE_SCALE), NOISE_REPETITIONS, "N m"),
        "response": Criterion("response", lin(0.1, 2.0), unit="k"),
        "delay": Criterion("delay", lin(0.0, 0.04), unit="s"),
        "pulses": Criterion("pulses", tuple(float(i) for i in range(PULSE_PROFILES)), unit="profile"),
    }


def model_value(parameter: str, position: float) -> float:
    """The value of ``parameter`` at ``position`` in [0, 1] of its range (a factor, or N m s for
    the hook friction)."""
    check_choice("model parameter", parameter, PARAMETERS)
    position = check_number("model position", position, low=0.0, high=1.0)
    lo, hi = FRICTION_RANGE_NMS if parameter == "hook.friction" else MODEL_RANGE
    return lo + position * (hi - lo)


def check_criteria(names) -> tuple[str, ...]:
    """Criterion names (one name or several), each one of :data:`CRITERIA`; None = all."""
    if names is None:
        return CRITERIA
    return check_choices("criterion", names, CRITERIA)


__all__ = [
    "BENCHMARK_TORQUE_LIMIT",
    "CRITERIA",
    "Criterion",
    "FRICTION_RANGE_NMS",
    "LEVELS",
    "MODEL_RANGE",
    "NOISE_REPETITIONS",
    "PARAMETERS",
    "PASS_SHARE",
    "PULSES_PER_JOINT",
    "PULSE_AMPLITUDE_NM",
    "PULSE_GAP_SHARE",
    "PULSE_PROFILES",
    "PULSE_WIDTH_S",
    "QUANTITIES",
    "TORQUE_SCALE",
    "check_criteria",
    "check_levels",
    "default_criteria",
    "model_value",
    "parameter_levels",
]
