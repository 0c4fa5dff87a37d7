"""energy_offset: against the swing above the target energy, with it below, none at the target."""

import numpy as np
import pytest

from brachiation_mj.control.swing_energy import DEFAULT_SHAPING, EnergyShaping, energy_offset
from brachiation_mj.errors import ParameterError


def test_the_offset_vanishes_at_the_target_energy():
    assert np.allclose(energy_offset(0.0, 3.0), 0.0)
    assert np.allclose(energy_offset(0.5, 0.0), 0.0)


def test_the_offset_opposes_the_swing_above_the_target_and_follows_it_below():
    a3 = DEFAULT_SHAPING.amplitude_rad[1]
    above = energy_offset(1.0, 3.0)
    below = energy_offset(-1.0, 3.0)
    assert above[1] < -0.9 * a3 and below[1] > 0.9 * a3
    assert np.allclose(energy_offset(1.0, -3.0), -above)


def test_the_offset_is_bounded_by_its_amplitude():
    opts = EnergyShaping(amplitude_rad=(0.3, 0.8), energy_scale_j=0.1, rate_scale=0.5)
    for e in (-10.0, -0.05, 0.05, 10.0):
        for w in (-20.0, -0.1, 0.1, 20.0):
            assert np.all(np.abs(energy_offset(e, w, opts)) <= np.array([0.3, 0.8]) + 1e-12)


def test_scales_must_be_positive():
    with pytest.raises(ParameterError):
        EnergyShaping(energy_scale_j=0.0)
    with pytest.raises(ParameterError):
        EnergyShaping(rate_scale=-1.0)
