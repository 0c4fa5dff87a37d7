"""Table 2 and 3 in SI units, their validation, and the mirrored view."""

import math

import numpy as np
import pytest

from brachiation_mj.errors import ParameterError
from brachiation_mj.robot import kinematics
from brachiation_mj.robot.params import (
    DT,
    FINAL_POSTURE,
    INITIAL_POSTURE,
    PAPER_MOTOR,
    PAPER_ROBOT,
    SWING_TIME,
    MotorParams,
    RobotParams,
    bar_spacing,
    mirror_state,
)


def test_table2_values_in_si():
    p = PAPER_ROBOT
    assert (p.m0, p.m1, p.m2, p.m3) == (0.260, 0.470, 0.380, 0.320)
    assert (p.l1, p.l2, p.l3) == (0.295, 0.295, 0.328)
    assert (p.a1, p.a2, p.a3) == (0.191, 0.054, 0.149)
    assert (p.I1, p.I2, p.I3) == (0.00809, 0.00283, 0.00293)
    assert (p.mu1, p.mu2, p.mu3) == (0.005, 0.0, 0.0)
    assert p.g == 9.81
    assert DT == 0.002 and SWING_TIME == 0.7


def test_table3_derived_joint_figures():
    m = PAPER_MOTOR
    assert m.stall_torque == pytest.approx(1.784, abs=5e-4)
    assert m.no_load_speed == pytest.approx(16.77, abs=5e-3)
    # Kt = Ke from the no-load speed; the stall current is the drive's current limit.
    assert m.torque_constant * m.no_load_speed_motor == pytest.approx(24.0, rel=1e-15)
    assert m.resistance * m.stall_current == pytest.approx(24.0, rel=1e-15)


def test_bar_spacing_and_postures():
    assert bar_spacing() == pytest.approx(0.24934, abs=1e-5)
    assert np.degrees(INITIAL_POSTURE) == pytest.approx([-25.0, -155.0, 25.0], abs=1e-12)
    assert np.degrees(FINAL_POSTURE) == pytest.approx([25.0, 155.0, -25.0], abs=1e-12)
    X = bar_spacing()
    np.testing.assert_allclose(kinematics.hook2(INITIAL_POSTURE), [-X, 0.0], atol=1e-15)
    np.testing.assert_allclose(kinematics.hook2(FINAL_POSTURE), [X, 0.0], atol=1e-15)
    # The body hangs vertically in both postures (theta1 + theta3 = 0).
    assert INITIAL_POSTURE[0] + INITIAL_POSTURE[2] == 0.0
    assert FINAL_POSTURE[0] + FINAL_POSTURE[2] == 0.0


@pytest.mark.parametrize("name", ["m0", "m1", "m2", "m3", "l1", "l2", "l3", "I1", "I2", "I3"])
@pytest.mark.parametrize("value", [0.0, -0.1, math.nan, math.inf])
def test_nonpositive_or_nonfinite_mass_length_inertia_rejected(name, value):
    with pytest.raises(ParameterError, match=rf"{name}.*{value!r}".replace("(", r"\(")):
        RobotParams(**{name: value})


@pytest.mark.parametrize("name,length", [("a1", "l1"), ("a2", "l2"), ("a3", "l3")])
def test_com_outside_link_rejected(name, length):
    too_far = getattr(PAPER_ROBOT, length) + 0.001
    with pytest.raises(ParameterError, match=rf"{name}={too_far!r}.*outside"):
        RobotParams(**{name: too_far})
    with pytest.raises(ParameterError, match=name):
        RobotParams(**{name: -0.01})


@pytest.mark.parametrize("name", ["mu1", "mu2", "mu3"])
def test_negative_friction_rejected(name):
    with pytest.raises(ParameterError, match=rf"{name}.*-0.001"):
        RobotParams(**{name: -0.001})


@pytest.mark.parametrize("value", [0.0, -33.1, math.nan])
def test_gear_ratio_must_be_positive(value):
    with pytest.raises(ParameterError, match=r"gear_ratio"):
        MotorParams(gear_ratio=value)


@pytest.mark.parametrize(
    "field,value",
    [
        ("rated_voltage", 0.0),
        ("stall_torque_motor", -1.0),
        ("no_load_speed_motor", math.inf),
        ("gear_efficiency", 1.5),
        ("gear_efficiency", 0.0),
    ],
)
def test_motor_validation(field, value):
    with pytest.raises(ParameterError, match=field):
        MotorParams(**{field: value})


def test_params_are_frozen_and_roundtrip():
    with pytest.raises(AttributeError):
        PAPER_ROBOT.m1 = 1.0  # type: ignore[misc]
    assert RobotParams.from_dict(PAPER_ROBOT.to_dict()) == PAPER_ROBOT
    assert MotorParams.from_dict(PAPER_MOTOR.to_dict()) == PAPER_MOTOR
    with pytest.raises(ParameterError, match="bogus"):
        RobotParams.from_dict({**PAPER_ROBOT.to_dict(), "bogus": 1.0})


def test_mirrored_view_swaps_the_arms():
    mir = PAPER_ROBOT.mirrored()
    for name, value in mir.mirrored().to_dict().items():
        assert value == pytest.approx(getattr(PAPER_ROBOT, name), rel=1e-14), name
    assert (mir.m1, mir.m2, mir.I1, mir.I2) == (0.380, 0.470, 0.00283, 0.00809)
    assert mir.a1 == pytest.approx(0.295 - 0.054)  # link 2's COM measured from its hook
    assert mir.a2 == pytest.approx(0.295 - 0.191)  # link 1's COM measured from the shoulder
    # The final posture, seen from hook 2, is the initial posture.
    np.testing.assert_allclose(mirror_state(FINAL_POSTURE), INITIAL_POSTURE, atol=1e-14)


def test_mirrored_view_is_the_same_physics():
    """Energy of a pose is the same seen from either hand.

    Kinetic energy agrees for motions that keep hook 2 still (the mirrored robot hangs from
    it): with hook 1 also still that means theta1' = 0 and theta2' + theta3' = 0.
    """
    from brachiation_mj.robot import dynamics

    rng = np.random.default_rng(3)
    q = rng.uniform(-np.pi, np.pi, (50, 3))
    s = rng.uniform(-5, 5, 50)
    qd = np.stack([np.zeros(50), s, -s], axis=-1)
    mq, mqd = mirror_state(q, qd)
    mir = PAPER_ROBOT.mirrored()
    np.testing.assert_allclose(dynamics.kinetic_energy(mq, mqd, mir), dynamics.kinetic_energy(q, qd), rtol=1e-12)
    # Potential differs by a constant shift of the reference point (hook 2 vs hook 1 height).
    h2 = kinematics.hook2(q)[:, 1]
    m_total = PAPER_ROBOT.m0 + PAPER_ROBOT.m1 + PAPER_ROBOT.m2 + PAPER_ROBOT.m3
    np.testing.assert_allclose(
        dynamics.potential_energy(mq, mir) + m_total * PAPER_ROBOT.g * h2,
        dynamics.potential_energy(q),
        atol=1e-12,
    )


def test_payload_is_a_point_mass_at_the_body_tip():
    from brachiation_mj.robot import dynamics

    mp = 0.1
    r = PAPER_ROBOT.with_payload(mp)
    p = PAPER_ROBOT
    assert PAPER_ROBOT.with_payload(0.0) is PAPER_ROBOT
    assert r.m3 == pytest.approx(p.m3 + mp, rel=1e-15)
    # same first and second moments about the shoulder as body + point mass
    assert r.m3 * r.a3 == pytest.approx(p.m3 * p.a3 + mp * p.l3, rel=1e-14)
    assert r.I3 + r.m3 * r.a3**2 == pytest.approx(p.I3 + p.m3 * p.a3**2 + mp * p.l3**2, rel=1e-14)
    # and so the same dynamics as eq. 2-9 with the payload's own terms added: potential energy check
    q = np.array([0.3, -2.0, 0.4])
    phi3 = q[0] + q[2]
    tip_z = -p.l1 * np.cos(q[0]) - p.l3 * np.cos(phi3)
    assert dynamics.potential_energy(q, r) == pytest.approx(
        dynamics.potential_energy(q, p) + mp * p.g * tip_z, rel=1e-12
    )
    with pytest.raises(ParameterError, match=r"payload mass must be a finite number >= 0 kg, got -0.1"):
        PAPER_ROBOT.with_payload(-0.1)


def test_a_swing_time_is_checked_and_counted_in_whole_steps():
    from brachiation_mj.robot.params import swing_steps

    assert swing_steps(0.7) == 350 and swing_steps(0.002) == 1  # 0.7 s of 2 ms steps; one step
    for between in (0.6455, 0.0005):  # between steps; below one
        with pytest.raises(ParameterError, match=rf"T={between} s is not a whole number of DT=0.002 s steps"):
            swing_steps(between)
    for bad, message in (("x", "T must be a number of seconds"), (math.inf, "T must be a finite number > 0 s")):
        with pytest.raises(ParameterError, match=message):
            swing_steps(bad)
