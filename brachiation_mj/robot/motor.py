"""The geared DC motors of Table 3: the torque envelope and the current drive.

The prototype's motors are torque (armature-current) controlled on a 24 V supply, the
current limited to the stall current. At joint speed ``omega`` the torque available is::

    |U| <= tau_s * min(1, 1 - sign(U) * omega / omega_0)        (N m, at the joint)

the torque-speed line when the motor drives, the stall torque when it brakes
(tau_s = 1.784 N m, omega_0 = 16.77 rad/s for Table 3; gear efficiency 1).
MuJoCo's ``dcmotor`` actuator is the same quasi-static motor: its control is the voltage,
tau_motor = Kt / R * (v - Ke * gear * omega), limited to the stall torque by ``forcerange``.
"""

from __future__ import annotations

import numpy as np

from brachiation_mj.errors import ParameterError
from brachiation_mj.robot.params import PAPER_MOTOR, MotorParams


def check_margin(margin) -> float:
    """The envelope safety margin as a float in [0, 1), else ParameterError naming it."""
    try:
        value = float(margin)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"margin must be a number in [0, 1), got {margin!r}") from exc
    if not (0.0 <= value < 1.0):
        raise ParameterError(f"margin must be in [0, 1), got {margin!r}")
    return value


def torque_limits(omega, motor: MotorParams = PAPER_MOTOR, margin: float = 0.0):
    """(lower, upper) joint torque (N m) the drive can give at joint speed ``omega`` (rad/s).

    ``margin`` in [0, 1) keeps that fraction of the envelope free (for feedback).
    Both bounds are linear in omega where they are not the stall torque.
    """
    scale = motor.stall_torque * (1.0 - check_margin(margin))
    x = np.asarray(omega, dtype=float) / motor.no_load_speed
    upper = scale * np.minimum(1.0, 1.0 - x)
    lower = -scale * np.minimum(1.0, 1.0 + x)
    return lower, upper


def envelope_margin(u, omega, motor: MotorParams = PAPER_MOTOR, margin: float = 0.0) -> np.ndarray:
    """Distance (N m) of torque ``u`` inside the envelope at ``omega``; negative outside."""
    lower, upper = torque_limits(omega, motor, margin)
    u = np.asarray(u, dtype=float)
    return np.minimum(upper - u, u - lower)


def dcmotor_torque(voltage, omega, motor: MotorParams = PAPER_MOTOR) -> np.ndarray:
    """Joint torque (N m) of MuJoCo's dcmotor at armature ``voltage`` (V) and joint ``omega``.

    tau = gear * clip(Kt / R * (v - Ke * gear * omega), +-tau_stall_motor).
    """
    kt = motor.torque_constant
    omega_m = motor.gear_ratio * np.asarray(omega, dtype=float)
    tau_m = kt / motor.resistance * (np.asarray(voltage, dtype=float) - kt * omega_m)
    tau_m = np.clip(tau_m, -motor.stall_torque_motor, motor.stall_torque_motor)
    return motor.gear_ratio * motor.gear_efficiency * tau_m


def drive_voltage(torque, omega, motor: MotorParams = PAPER_MOTOR) -> np.ndarray:
    """Armature voltage (V) a current drive applies to deliver joint ``torque`` at ``omega``.

    The drive sets the current i = tau / (gear * eta * Kt), limited to the stall current,
    and applies v = R i + Ke * omega_motor (voltage balance), clipped to the supply.
    Inside the envelope, ``dcmotor_torque(drive_voltage(u, w), w) == u``.
    """
    kt = motor.torque_constant
    current = np.asarray(torque, dtype=float) / (motor.gear_ratio * motor.gear_efficiency * kt)
    current = np.clip(current, -motor.stall_current, motor.stall_current)
    omega_m = motor.gear_ratio * np.asarray(omega, dtype=float)
    v = motor.resistance * current + kt * omega_m
    return np.clip(v, -motor.rated_voltage, motor.rated_voltage)
