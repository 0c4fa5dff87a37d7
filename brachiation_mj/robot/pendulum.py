"""The robot as a rigid pendulum: its free oscillation with the shoulder joints held.

The paper chose its swing time T = 0.7 s from the robot's free oscillation. With theta2 and
theta3 held, eq. 2-9's first row (mu1 = 0) is a compound pendulum about the hook::

    A11(theta2, theta3) theta1'' + W1(theta1) = 0,
    W1(theta1) = g [(m0 l1 + m1 a1 + m2 l1 + m3 l1) sin theta1 + m2 a2 sin phi2 + m3 a3 sin phi3]
               = M g d sin(theta1 - theta1_eq),

with A11 the locked body's inertia about the hook and M g d the amplitude of its gravity
torque. Its period at amplitude theta0 (from the equilibrium) is

    P(theta0) = 4 sqrt(A11 / (M g d)) K(sin^2(theta0 / 2))     (K: complete elliptic integral, parameter m)

which is 2 pi sqrt(A11 / (M g d)) for small theta0. A swing from one bar to the next is half
an oscillation, so P / 2 is the swing time the free motion suggests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from scipy.special import ellipk

from brachiation_mj.checks import check_number
from brachiation_mj.robot.dynamics import as_state, mass_matrix_entries
from brachiation_mj.robot.params import PAPER_ROBOT, RobotParams


@dataclass(frozen=True)
class LockedPendulum:
    """The robot with theta2, theta3 held: inertia about the hook, gravity torque amplitude, rest angle."""

    inertia_kgm2: float
    gravity_torque_nm: float
    equilibrium_theta1_rad: float

    def period_s(self, amplitude_rad: float = 0.0) -> float:
        """Period (s) of a free oscillation of ``amplitude_rad`` about the equilibrium, in [0, pi)."""
        a = check_number("amplitude_rad", amplitude_rad, low=0.0, high=math.pi, high_open=True)
        return 4.0 * math.sqrt(self.inertia_kgm2 / self.gravity_torque_nm) * float(ellipk(math.sin(a / 2.0) ** 2))

    def to_dict(self) -> dict[str, float]:
        """The pendulum's figures as JSON-ready numbers: inertia (kg m^2), gravity torque (N m),
        equilibrium theta1 (rad) and the small-swing period (s)."""
        return {
            "inertia_kgm2": self.inertia_kgm2,
            "gravity_torque_nm": self.gravity_torque_nm,
            "equilibrium_theta1_rad": self.equilibrium_theta1_rad,
            "period_small_s": self.period_s(0.0),
        }


def locked_pendulum(posture, robot: RobotParams = PAPER_ROBOT) -> LockedPendulum:
    """The pendulum of ``robot`` with its shoulders held at ``posture``'s theta2, theta3 (rad).

    ``posture`` is a paper-order (theta1, theta2, theta3); theta1 is ignored. For the robot
    hanging from hand 2, pass ``robot.mirrored()`` and the mirrored posture.
    """
    q = as_state("posture", posture)
    t2, t3 = float(q[1]), float(q[2])
    p = robot
    inertia = float(mass_matrix_entries(t2, t3, p)[0])
    # W1(theta1) = g [c0 sin th1 + m2 a2 sin(th1 + t2 + t3) + m3 a3 sin(th1 + t3)] = C sin th1 + S cos th1
    c0 = p.m0 * p.l1 + p.m1 * p.a1 + p.m2 * p.l1 + p.m3 * p.l1
    C = p.g * (c0 + p.m2 * p.a2 * math.cos(t2 + t3) + p.m3 * p.a3 * math.cos(t3))
    S = p.g * (p.m2 * p.a2 * math.sin(t2 + t3) + p.m3 * p.a3 * math.sin(t3))
    return LockedPendulum(
        inertia_kgm2=inertia, gravity_torque_nm=math.hypot(C, S), equilibrium_theta1_rad=-math.atan2(S, C)
    )
