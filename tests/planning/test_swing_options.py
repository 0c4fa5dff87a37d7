"""A swing's time: any finite T > 0, snapped to its whole number of DT steps where it is one."""

from __future__ import annotations

import math

import pytest

from brachiation_mj.errors import ParameterError
from brachiation_mj.planning.swing_options import check_swing_time


def test_a_time_on_the_grid_is_snapped_and_one_off_it_is_kept():
    assert check_swing_time(0.7 + 1e-12) == 0.7  # 350 steps of 2 ms within the step tolerance
    assert check_swing_time(0.6455) == 0.6455  # between two steps: solved as given
    with pytest.raises(ParameterError, match="T must be a finite number > 0 s"):
        check_swing_time(-math.inf)
    with pytest.raises(ParameterError, match="T must be a number of seconds"):
        check_swing_time("auto")
