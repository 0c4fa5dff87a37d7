"""Hanging postures for any gap: the paper's postures, geometry, mirrored robot, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from brachiation_mj.errors import ParameterError
from brachiation_mj.robot import kinematics
from brachiation_mj.robot.params import FINAL_POSTURE, INITIAL_POSTURE, PAPER_ROBOT, bar_spacing
from brachiation_mj.robot.postures import REACH_MARGIN, gap_postures, hanging_posture

X0 = bar_spacing(PAPER_ROBOT)


def test_paper_postures_are_the_rule_at_the_paper_spacing():
    q0, qf = gap_postures(X0, X0)
    np.testing.assert_allclose(q0, INITIAL_POSTURE, atol=1e-14)
    np.testing.assert_allclose(qf, FINAL_POSTURE, atol=1e-14)


@settings(max_examples=200, deadline=None)
@given(dx=st.floats(-0.5, 0.5), dz=st.floats(-0.3, 0.3))
def test_hook2_lands_on_the_bar_and_the_body_hangs(dx, dz):
    d = math.hypot(dx, dz)
    if not (REACH_MARGIN <= d <= 2 * PAPER_ROBOT.l1 - REACH_MARGIN):
        with pytest.raises(ParameterError, match="no hanging posture reaches"):
            hanging_posture(dx, dz)
        return
    q = hanging_posture(dx, dz)
    np.testing.assert_allclose(kinematics.hook2(q), [dx, dz], atol=1e-12)
    phi = kinematics.link_angles(q)
    assert abs(phi[2]) < 1e-15  # the body's absolute angle: hanging straight down
    s = kinematics.shoulder(q)
    # the shoulder is the lower of the two possible elbows: its mirror image across the line
    # from hook 1 to hook 2 (the other solution) is not below it
    u = np.array([dx, dz]) / d
    other = 2.0 * np.dot(s, u) * u - s
    assert s[1] <= other[1] + 1e-12


def test_mirrored_robot_and_height_offsets():
    m = PAPER_ROBOT.mirrored()
    q0, qf = gap_postures(0.22, 0.27, 0.01, -0.015, robot=m)
    np.testing.assert_allclose(kinematics.hook2(q0, m), [-0.22, 0.01], atol=1e-12)
    np.testing.assert_allclose(kinematics.hook2(qf, m), [0.27, -0.015], atol=1e-12)


def test_unreachable_and_bad_spacings_name_the_value():
    with pytest.raises(ParameterError, match=r"dx=0.6 m"):
        hanging_posture(0.6, 0.0)
    with pytest.raises(ParameterError, match=r"spacing_front must be > 0, got -0.1"):
        gap_postures(X0, -0.1)
    with pytest.raises(ParameterError, match=r"dz must be a finite number, got nan"):
        hanging_posture(0.2, float("nan"))
