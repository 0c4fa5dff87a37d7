"""The robustness study's conditions: a factor set to a level, and the scenarios by name."""

from __future__ import annotations

import dataclasses
import math

import pytest

from brachiation_mj.errors import ParameterError
from brachiation_mj.sim import scenario as sc
from brachiation_mj.studies.robustness_conditions import SWEEP_FACTORS, condition, conditions, with_level


def test_condition_names():
    assert condition("realistic x3") == sc.REALISTIC.scaled(3.0)
    assert condition("delay x2") == sc.Scenario(delay=0.01)  # the realistic 5 ms delay, doubled
    assert set(conditions()) == {
        "nominal",
        "realistic",
        "mass x2",
        "motor x2",
        "friction x2",
        "start x2",
        "encoder x2",
        "delay x2",
    }
    with pytest.raises(ParameterError, match="'wind x2'"):
        condition("wind x2")
    with pytest.raises(ParameterError, match="bad scale"):
        condition("mass xtwo")


def test_with_level_sets_one_factor_and_keeps_the_others():
    base = sc.REALISTIC
    assert set(SWEEP_FACTORS) == {"mass", "motor", "friction", "start-angle", "start-velocity", "encoder", "delay"}
    assert with_level(base, "friction", 0.04) == dataclasses.replace(base, friction=0.04)
    assert with_level(base, "start-angle", 2.0).start == (2.0, base.start[1])
    assert with_level(base, "start-velocity", 5.0).start == (base.start[0], 5.0)
    assert with_level(base, "encoder", 1024).encoder == 1024
    with pytest.raises(ParameterError, match="whole number of counts"):
        with_level(base, "encoder", 100.5)
    with pytest.raises(ParameterError, match="delay level must be >= 0"):
        with_level(base, "delay", -0.01)
    with pytest.raises(ParameterError, match="delay level must be a finite number"):
        with_level(base, "delay", math.nan)
    with pytest.raises(ParameterError, match="factor must be one of"):
        with_level(base, "wind", 1.0)
