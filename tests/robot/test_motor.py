"""The motor envelope and the current-drive model (Table 3)."""

import numpy as np
import pytest

from brachiation_mj.errors import ParameterError
from brachiation_mj.robot import motor
from brachiation_mj.robot.params import PAPER_MOTOR


def test_envelope_corners():
    w0 = PAPER_MOTOR.no_load_speed
    lo, hi = motor.torque_limits(np.array([0.0, 0.5 * w0, w0, -0.5 * w0]))
    np.testing.assert_allclose(hi, [1.78409, 0.892045, 0.0, 1.78409], rtol=1e-6)
    np.testing.assert_allclose(lo, [-1.78409, -1.78409, -1.78409, -0.892045], rtol=1e-6)
    lo_m, hi_m = motor.torque_limits(0.0, margin=0.25)
    assert hi_m == pytest.approx(0.75 * 1.78409, rel=1e-6) and lo_m == -hi_m


@pytest.mark.parametrize("margin", [-0.1, 1.0, 2.0, float("nan")])
def test_margin_outside_unit_interval(margin):
    with pytest.raises(ParameterError, match="margin"):
        motor.torque_limits(0.0, margin=margin)


def test_drive_voltage_delivers_the_torque_inside_the_envelope():
    rng = np.random.default_rng(0)
    w = rng.uniform(-16, 16, 2000)
    lo, hi = motor.torque_limits(w)
    u = lo + rng.uniform(0.01, 0.99, w.size) * (hi - lo)
    v = motor.drive_voltage(u, w)
    assert np.all(np.abs(v) <= 24.0 + 1e-12)
    np.testing.assert_allclose(motor.dcmotor_torque(v, w), u, rtol=1e-10, atol=1e-12)
    assert np.all(motor.envelope_margin(u, w) > 0)


def test_outside_the_envelope_the_drive_saturates_at_the_limit():
    w = np.array([8.0, -8.0, 0.0])
    v = motor.drive_voltage(np.array([5.0, -5.0, 5.0]), w)
    lo, hi = motor.torque_limits(w)
    delivered = motor.dcmotor_torque(v, w)
    np.testing.assert_allclose(delivered, [hi[0], lo[1], hi[2]], rtol=1e-10)
