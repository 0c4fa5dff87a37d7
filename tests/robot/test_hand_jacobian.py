"""The hand's position Jacobian: its product with the rates is the hand's velocity (eqs. 2-1 .. 2-8)."""

from __future__ import annotations

import numpy as np

from brachiation_mj.robot import kinematics
from brachiation_mj.robot.hand_jacobian import hook2_jacobian
from brachiation_mj.robot.params import INITIAL_POSTURE, PAPER_ROBOT


def test_hook2_jacobian_times_the_rates_is_the_hands_velocity():
    rng = np.random.default_rng(3)
    postures = [np.asarray(INITIAL_POSTURE), *rng.uniform(-np.pi, np.pi, (20, 3))]
    for q in postures:
        qd = rng.uniform(-10.0, 10.0, 3)  # rad/s
        v = hook2_jacobian(q, PAPER_ROBOT) @ qd
        # central differences at 1e-7 rad: within 1e-7 m/s of the closed form at rates of 10 rad/s
        np.testing.assert_allclose(v, kinematics.hook2_velocity_xz(q, qd, PAPER_ROBOT), rtol=0, atol=1e-7)
