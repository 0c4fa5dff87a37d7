"""The tasks' Gaussian reward: dm_control's tolerance, value for value."""

from __future__ import annotations

import numpy as np
import pytest
from dm_control.utils import rewards

from brachiation_mj.robot.params import PAPER_ROBOT, bar_spacing
from brachiation_mj.suite.reward import VALUE_AT_MARGIN, gaussian, gaussian_reward, reward_margin


def test_the_margin_is_twice_the_bar_spacing():
    assert reward_margin() == 2.0 * bar_spacing(PAPER_ROBOT) == pytest.approx(2 * 0.24934, abs=1e-5)


def test_one_at_the_bar_and_a_tenth_at_the_margin():
    margin = reward_margin()
    assert gaussian_reward(0.0, margin) == 1.0
    assert gaussian_reward(margin, margin) == pytest.approx(VALUE_AT_MARGIN, rel=1e-12)
    assert np.isnan(gaussian_reward(float("nan"), margin))


def test_equals_dm_control_tolerance_bit_for_bit():
    margin = reward_margin()
    distances = np.random.default_rng(0).uniform(0.0, 3.0 * margin, 2000)
    ours = [gaussian_reward(float(d), margin) for d in distances]
    theirs = [
        float(rewards.tolerance(float(d), bounds=(0, 0), margin=margin, sigmoid="gaussian", value_at_margin=0.1))
        for d in distances
    ]
    assert ours == theirs
    np.testing.assert_allclose(gaussian(distances, margin), theirs, rtol=1e-14)
