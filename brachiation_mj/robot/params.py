"""The robot and its motors in SI units: Tables 2 and 3 of the paper, and the postures.

This module is the single Python source of truth for every number of the paper. The MJCF
(``assets/brachiation_robot.xml``) holds the same numbers once more, and
``tests/mjcf/test_loader.py`` proves that the two agree.

Conventions (paper eqs. 2-1 .. 2-8): x forward, y up (z up in MuJoCo). ``theta1`` is link 1's
angle from the downward vertical at the hook, ``theta3`` link 3's angle relative to link 1,
``theta2`` link 2's angle relative to link 3. Positive angles turn a hanging link toward +x.
Arrays are in the paper's order (theta1, theta2, theta3) unless a name says otherwise.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass

from brachiation_mj.errors import ParameterError

#: Simulation step of the paper (s), also MuJoCo's timestep.
DT: float = 0.002
#: Swing time of the paper (s), chosen from the prototype's free swing.
SWING_TIME: float = 0.7
#: Half the angle between the two arms' holds, as Table 2 gives it (deg -> rad).
HOLD_ANGLE: float = math.radians(25.0)
#: Initial posture (theta1, theta2, theta3) in rad: link 1 on bar_pivot, link 2 on bar_rear.
INITIAL_POSTURE: tuple[float, float, float] = (
    -HOLD_ANGLE,
    -math.radians(155.0),
    HOLD_ANGLE,
)
#: Final posture (theta1, theta2, theta3) in rad: link 2's hand on bar_target.
FINAL_POSTURE: tuple[float, float, float] = (
    HOLD_ANGLE,
    math.radians(155.0),
    -HOLD_ANGLE,
)
#: Radius of the ladder bars (m). Not in the paper; 10 mm as the prototype's ladder suggests.
BAR_RADIUS: float = 0.010
#: Distance (m) of hook2_tip from bar_rear's axis at which the opened hand closes again after
#: letting go: the finger's reach (14 mm from the tip) plus the bar's radius (10 mm) and a margin of 6 mm,
#: so the closing finger cannot land in the bar.
HAND_RELEASE_DISTANCE: float = 0.03


def _check_positive(name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
        raise ParameterError(f"{name} must be a finite number > 0, got {value!r}")


def _from_dict(cls, data: dict[str, float], what: str):
    """``cls(**data)``; ParameterError ``unknown <what> parameter(s)`` naming keys that are no field."""
    unknown = set(data) - {f.name for f in dataclasses.fields(cls)}
    if unknown:
        raise ParameterError(f"unknown {what} parameter(s): {sorted(unknown)}")
    return cls(**data)


def _check_nonnegative(name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0.0):
        raise ParameterError(f"{name} must be a finite number >= 0, got {value!r}")


@dataclass(frozen=True)
class RobotParams:
    """Table 2 in SI units.

    Link 1 holds the bar, link 2 reaches for the next one, link 3 is the body. ``a1`` is
    measured from the hook, ``a2`` and ``a3`` from the shoulder. ``I`` is each link's moment of
    inertia about its own centre of mass, about the axis normal to the plane of motion.
    ``mu1`` is the viscous friction of the hook on the bar, ``mu2`` and ``mu3`` those of the
    shoulder joints (zero by the paper's assumption 2).
    """

    m0: float = 0.260  # kg, joint lump (motors, gears) on the shoulder axis
    m1: float = 0.470  # kg
    m2: float = 0.380  # kg
    m3: float = 0.320  # kg
    l1: float = 0.295  # m
    l2: float = 0.295  # m
    l3: float = 0.328  # m
    a1: float = 0.191  # m, from the hook
    a2: float = 0.054  # m, from the shoulder
    a3: float = 0.149  # m, from the shoulder
    I1: float = 0.00809  # kg m^2, about the COM
    I2: float = 0.00283  # kg m^2
    I3: float = 0.00293  # kg m^2
    mu1: float = 0.005  # N m s/rad, hook on bar
    mu2: float = 0.0  # N m s/rad, shoulder joint of link 2
    mu3: float = 0.0  # N m s/rad, shoulder joint of link 3
    g: float = 9.81  # m/s^2 (the paper gives none; MuJoCo's default)

    def __post_init__(self) -> None:
        for name in ("m0", "m1", "m2", "m3"):
            _check_positive(name, getattr(self, name))
        for name in ("l1", "l2", "l3", "I1", "I2", "I3"):
            _check_positive(name, getattr(self, name))
        for a_name, l_name in (("a1", "l1"), ("a2", "l2"), ("a3", "l3")):
            a, length = getattr(self, a_name), getattr(self, l_name)
            _check_nonnegative(a_name, a)
            if a > length:
                raise ParameterError(
                    f"{a_name}={a!r} m puts the centre of mass outside its link ({l_name}={length!r} m)"
                )
        for name in ("mu1", "mu2", "mu3", "g"):
            _check_nonnegative(name, getattr(self, name))

    def replace(self, **changes: float) -> RobotParams:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def mirrored(self) -> RobotParams:
        """The same robot seen with link 2 holding the bar.

        The arms swap roles: the new link 1 is the old link 2, its COM distance now measured
        from its hook (``l2 - a2``); the new link 2 is the old link 1, its COM distance
        measured from the shoulder (``l1 - a1``). The shoulder frictions swap with them.
        ``mirrored().mirrored() == self``. Use :func:`mirror_state` for the angles.
        """
        return RobotParams(
            m0=self.m0,
            m1=self.m2,
            m2=self.m1,
            m3=self.m3,
            l1=self.l2,
            l2=self.l1,
            l3=self.l3,
            a1=self.l2 - self.a2,
            a2=self.l1 - self.a1,
            a3=self.a3,
            I1=self.I2,
            I2=self.I1,
            I3=self.I3,
            mu1=self.mu1,
            mu2=self.mu3,
            mu3=self.mu2,
            g=self.g,
        )

    def with_payload(self, mass_kg: float) -> RobotParams:
        """The robot carrying a point mass ``mass_kg`` (kg) at the tip of its body (link 3).

        A battery or a camera at the end of the trunk: link 3's mass, COM distance from the
        shoulder and inertia about its new COM become those of link 3 and the point together,
        m3' = m3 + mp, a3' = (m3 a3 + mp l3) / m3', I3' = I3 + m3 (a3 - a3')^2 + mp (l3 - a3')^2.
        ``with_payload(0)`` is the robot itself.
        """
        if (
            isinstance(mass_kg, bool)
            or not isinstance(mass_kg, (int, float))
            or not math.isfinite(mass_kg)
            or mass_kg < 0.0
        ):
            raise ParameterError(f"payload mass must be a finite number >= 0 kg, got {mass_kg!r}")
        if mass_kg == 0.0:
            return self
        m3 = self.m3 + mass_kg
        a3 = (self.m3 * self.a3 + mass_kg * self.l3) / m3
        I3 = self.I3 + self.m3 * (self.a3 - a3) ** 2 + mass_kg * (self.l3 - a3) ** 2
        return self.replace(m3=m3, a3=a3, I3=I3)

    def to_dict(self) -> dict[str, float]:
        """The parameters as a dict of field name to value (SI units)."""
        return dataclasses.asdict(self)

    def to_json(self) -> str:
        """The parameters as one line of JSON, keys sorted."""
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_dict(cls, data: dict[str, float]) -> RobotParams:
        """The robot of ``data`` (field names to values); ParameterError names unknown keys."""
        return _from_dict(cls, data, "robot")


@dataclass(frozen=True)
class MotorParams:
    """Table 3: escap 28L28-416E DC motor with an escap R22 gearhead.

    Motor-side numbers as the catalogue gives them; joint-side numbers are derived.
    ``stall_torque_motor`` is 0.55 kgf cm = 0.0539366 N m, rounded to 0.0539 N m (docs/paper.md).
    The drive is current (torque) controlled with its current limited to the stall current.
    """

    rated_voltage: float = 24.0  # V
    stall_torque_motor: float = 0.0539  # N m at the motor shaft
    no_load_speed_motor: float = 5300.0 * 2.0 * math.pi / 60.0  # rad/s at the motor shaft
    gear_ratio: float = 33.1
    gear_efficiency: float = 1.0  # not given by the paper
    power: float = 7.6  # W, catalogue rating (informative only)

    def __post_init__(self) -> None:
        _check_positive("rated_voltage", self.rated_voltage)
        _check_positive("stall_torque_motor", self.stall_torque_motor)
        _check_positive("no_load_speed_motor", self.no_load_speed_motor)
        _check_positive("gear_ratio", self.gear_ratio)
        _check_positive("gear_efficiency", self.gear_efficiency)
        if self.gear_efficiency > 1.0:
            raise ParameterError(f"gear_efficiency must be in (0, 1], got {self.gear_efficiency!r}")
        _check_positive("power", self.power)

    @property
    def stall_torque(self) -> float:
        """Joint-side stall torque (N m): 1.784 for Table 3."""
        return self.stall_torque_motor * self.gear_ratio * self.gear_efficiency

    @property
    def no_load_speed(self) -> float:
        """Joint-side no-load speed (rad/s): 16.77 for Table 3."""
        return self.no_load_speed_motor / self.gear_ratio

    @property
    def torque_constant(self) -> float:
        """Kt = Ke (N m/A = V s/rad), motor side, from V = Ke * omega_noload."""
        return self.rated_voltage / self.no_load_speed_motor

    @property
    def resistance(self) -> float:
        """Armature resistance R (ohm), from the stall current V / R = tau_stall / Kt."""
        return self.rated_voltage * self.torque_constant / self.stall_torque_motor

    @property
    def stall_current(self) -> float:
        """Stall current (A): the drive's current limit."""
        return self.stall_torque_motor / self.torque_constant

    def replace(self, **changes: float) -> MotorParams:
        """A copy with the fields ``changes`` names replaced."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, float]:
        """The parameters as a dict of field name to value (SI units)."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, float]) -> MotorParams:
        """The motor of ``data`` (field names to values); ParameterError names unknown keys."""
        return _from_dict(cls, data, "motor")


PAPER_ROBOT = RobotParams()
PAPER_MOTOR = MotorParams()


def swing_steps(T, dt: float = DT) -> int:
    """Number of ``dt`` steps in the swing time ``T`` (s); ParameterError naming the value
    unless T is a finite number > 0 (:func:`check_seconds`) and a whole number of steps
    (:func:`whole_steps`)."""
    n = whole_steps(check_seconds(T), dt)
    if n is None:
        raise ParameterError(f"T={T!r} s is not a whole number of DT={dt!r} s steps")
    return n


def check_seconds(T) -> float:
    """A swing time ``T`` (s) as a float; ParameterError naming the value unless it is a finite
    number > 0."""
    try:
        value = float(T)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"T must be a number of seconds, got {T!r}") from exc
    if not (math.isfinite(value) and value > 0.0):
        raise ParameterError(f"T must be a finite number > 0 s, got {T!r}")
    return value


#: Relative tolerance of a time's being a whole number of steps (:func:`whole_steps`).
STEP_TOLERANCE: float = 1e-9


def whole_steps(T: float, dt: float = DT) -> int | None:
    """The number n >= 1 of ``dt`` steps that ``T`` (s) is, to :data:`STEP_TOLERANCE` relative,
    or None where it is not a whole number of steps."""
    n = round(T / dt)
    if n < 1 or abs(n * dt - T) > STEP_TOLERANCE * max(1.0, n * dt):
        return None
    return int(n)


def bar_spacing(robot: RobotParams = PAPER_ROBOT) -> float:
    """Bar spacing X = 2 l1 sin 25 deg (m): 0.24934 for Table 2."""
    return 2.0 * robot.l1 * math.sin(HOLD_ANGLE)


def mirror_state(q, qd=None):
    """Angles (and velocities) of the same pose seen with link 2 holding the bar.

    Link 2's absolute angle phi2 = theta1 + theta2 + theta3 points from the shoulder to hook 2;
    seen from hook 2 the link points the other way, so the new theta1 is phi2 - pi. The new
    theta3 is the body's absolute angle minus that, and the new theta2 turns link 1
    (reversed, now measured from the shoulder) relative to the body. Angles are wrapped to
    [-pi, pi). Paper order; any leading batch shape.
    """
    import numpy as np

    q = np.asarray(q, dtype=float)
    t1, t2, t3 = q[..., 0], q[..., 1], q[..., 2]
    phi2 = t1 + t2 + t3
    phi3 = t1 + t3
    n1 = phi2 - math.pi
    n3 = phi3 - n1
    n2 = (t1 + math.pi) - phi3
    out = np.stack([n1, n2, n3], axis=-1)
    out = (out + math.pi) % (2.0 * math.pi) - math.pi
    if qd is None:
        return out
    qd = np.asarray(qd, dtype=float)
    w1, w2, w3 = qd[..., 0], qd[..., 1], qd[..., 2]
    nw1 = w1 + w2 + w3
    nw3 = (w1 + w3) - nw1
    nw2 = w1 - (w1 + w3)
    return out, np.stack([nw1, nw2, nw3], axis=-1)


#: Fields of each dataclass, for documentation and the CLI.
ROBOT_FIELDS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(RobotParams))
MOTOR_FIELDS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(MotorParams))

__all__ = [
    "BAR_RADIUS",
    "DT",
    "FINAL_POSTURE",
    "HAND_RELEASE_DISTANCE",
    "HOLD_ANGLE",
    "INITIAL_POSTURE",
    "MOTOR_FIELDS",
    "PAPER_MOTOR",
    "PAPER_ROBOT",
    "ROBOT_FIELDS",
    "STEP_TOLERANCE",
    "SWING_TIME",
    "MotorParams",
    "RobotParams",
    "bar_spacing",
    "check_seconds",
    "mirror_state",
    "swing_steps",
    "whole_steps",
]
