"""The swing's energy steered by the torso: a shoulder offset in phase with the swing that pumps
the hanging body, or works against it, by the sign of its energy's error.

The hook is a passive pivot: the shoulders change the mechanical energy E = T + V (eq. 2-9's,
:func:`brachiation_mj.robot.dynamics.total_energy`) only through the work of their torques,
dE/dt = U_s . q_s' (less the hook friction). A body that hangs rigidly swings with its energy
nearly constant, and damping its shoulders removes little (they barely move). The
:func:`energy_offset` moves them: added to the reference of the hanging shape it swings the
shoulders (mostly theta3, the torso) by

    delta q_s = -A sat((E - E*) / E_s) tanh(theta1' / w),

against link 1's swing while E is above the setpoint E*, with it while E is below (pumping),
and not at all at E*. E is the full energy, shoulders' motion included, which the offset itself
swings by about 0.5 J within a swing, so the law does not hold E at E*: the hanging swing
settles into one cycle whose back apexes carry about 0.5 J more than E*, reached from above as
from below (the recovery's use: :mod:`brachiation_mj.control.recovery`). The offset is bounded
by A, so the shape stays clear of the bars.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from brachiation_mj.checks import check_positive


@dataclasses.dataclass(frozen=True)
class EnergyShaping:
    """The offset's options: ``amplitude_rad`` A per shoulder (theta2, theta3; rad),
    ``energy_scale_j`` E_s (J) over which the offset saturates, ``rate_scale`` w (rad/s) of
    link 1's rate over which it saturates."""

    amplitude_rad: tuple[float, float] = (0.0, 1.0)
    energy_scale_j: float = 0.05
    rate_scale: float = 1.0

    def __post_init__(self) -> None:
        check_positive("energy_scale_j", self.energy_scale_j)
        check_positive("rate_scale", self.rate_scale)


#: The options the recovery's hanging phase uses.
DEFAULT_SHAPING = EnergyShaping()


def energy_offset(excess_j: float, swing_rate: float, options: EnergyShaping = DEFAULT_SHAPING) -> np.ndarray:
    """The shoulders' offset (rad, theta2 and theta3) for the energy ``excess_j`` = E - E* (J)
    at link 1's rate ``swing_rate`` (rad/s): negative work on the swing for a positive excess
    (module docstring)."""
    e = min(max(excess_j / options.energy_scale_j, -1.0), 1.0)
    return -np.asarray(options.amplitude_rad, dtype=float) * e * math.tanh(swing_rate / options.rate_scale)


__all__ = ["DEFAULT_SHAPING", "EnergyShaping", "energy_offset"]
