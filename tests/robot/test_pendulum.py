"""The locked-joint pendulum against eq. 2-9 integrated numerically."""

from __future__ import annotations

import math

import numpy as np
import pytest

from brachiation_mj.errors import ParameterError
from brachiation_mj.robot import dynamics
from brachiation_mj.robot.params import INITIAL_POSTURE, PAPER_ROBOT, mirror_state
from brachiation_mj.robot.pendulum import locked_pendulum


def _integrated_period(posture, amplitude, robot):
    """Period of eq. 2-9 with theta2, theta3 held (their rows ignored), by RK4 and the second
    velocity zero crossing interpolated."""
    robot = robot.replace(mu1=0.0)
    pend = locked_pendulum(posture, robot)
    q = np.array([pend.equilibrium_theta1_rad + amplitude, posture[1], posture[2]])
    A11 = dynamics.mass_matrix(q, robot)[0, 0]

    def acc(t1, w1):
        qq = np.array([t1, q[1], q[2]])
        return -dynamics.bias_forces(qq, np.array([w1, 0.0, 0.0]), robot)[0] / A11

    dt, t, t1, w1, crossings = 1e-4, 0.0, q[0], 0.0, []
    while len(crossings) < 2:
        k1 = (w1, acc(t1, w1))
        k2 = (w1 + dt / 2 * k1[1], acc(t1 + dt / 2 * k1[0], w1 + dt / 2 * k1[1]))
        k3 = (w1 + dt / 2 * k2[1], acc(t1 + dt / 2 * k2[0], w1 + dt / 2 * k2[1]))
        k4 = (w1 + dt * k3[1], acc(t1 + dt * k3[0], w1 + dt * k3[1]))
        t1n = t1 + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        w1n = w1 + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        if t > 0 and w1 != 0.0 and np.sign(w1n) != np.sign(w1):
            crossings.append(t + dt * w1 / (w1 - w1n))
        t, t1, w1 = t + dt, t1n, w1n
    return crossings[1]


@pytest.mark.parametrize("amplitude", [math.radians(2.0), math.radians(25.0)])
@pytest.mark.parametrize("hand", [1, 2])
def test_period_equals_eq_2_9_integrated(hand, amplitude):
    robot = PAPER_ROBOT if hand == 1 else PAPER_ROBOT.mirrored()
    posture = np.array(INITIAL_POSTURE) if hand == 1 else mirror_state(np.array(INITIAL_POSTURE))
    expected = locked_pendulum(posture, robot).period_s(amplitude)
    assert _integrated_period(posture, amplitude, robot) == pytest.approx(expected, rel=2e-6)


def test_equilibrium_has_no_gravity_torque_and_bad_amplitude():
    pend = locked_pendulum(INITIAL_POSTURE)
    q = np.array([pend.equilibrium_theta1_rad, INITIAL_POSTURE[1], INITIAL_POSTURE[2]])
    assert abs(dynamics.bias_forces(q, np.zeros(3), PAPER_ROBOT.replace(mu1=0.0))[0]) < 1e-14
    assert pend.period_s(math.radians(25.0)) > pend.period_s(0.0)
    with pytest.raises(ParameterError, match="amplitude_rad must be < 3.14159"):
        pend.period_s(math.pi)
