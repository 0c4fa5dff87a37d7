"""The conditions of the robustness study (:mod:`brachiation_mj.studies.robustness`): what a
sweep varies and the named scenarios a study runs under.

A sweep sets one factor of a scenario (:data:`SWEEP_FACTORS`) to each of its levels
(:func:`with_level`); a condition is a scenario by name (:func:`condition`): ``nominal``,
``realistic``, one realistic factor alone, each optionally scaled (``realistic x3``, ``mass
x2``); :func:`conditions` lists the usual ones.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from brachiation_mj.checks import check_choice, check_number
from brachiation_mj.errors import ParameterError
from brachiation_mj.sim import scenario as sc

#: Sweepable factors and the Scenario field (and start component) each sets.
SWEEP_FACTORS: dict[str, str] = {
    "mass": "level: factor 1 +- L on each body's mass, COM distance and inertia",
    "motor": "level: factor 1 +- L on each dcmotor's R and Kt",
    "friction": "hook friction mu1 uniform in [0, L] N m s",
    "start-angle": "initial angles +- L deg",
    "start-velocity": "initial rates +- L deg/s",
    "encoder": "L counts per revolution (0: true state)",
    "delay": "L s from the sample to the motor",
}


def with_level(scenario: sc.Scenario, factor: str, level: float) -> sc.Scenario:
    """``scenario`` with one factor (a name of :data:`SWEEP_FACTORS`) set to ``level``."""
    check_choice("factor", factor, SWEEP_FACTORS)
    level = check_number(f"{factor} level", level, low=0.0)
    if factor == "start-angle":
        return dataclasses.replace(scenario, start=(level, scenario.start[1]))
    if factor == "start-velocity":
        return dataclasses.replace(scenario, start=(scenario.start[0], level))
    if factor == "encoder":
        if level != int(level):
            raise ParameterError(f"encoder level must be a whole number of counts, got {level!r}")
        return dataclasses.replace(scenario, encoder=int(level))
    change: dict[str, Any] = {factor: level}
    return dataclasses.replace(scenario, **change)


def conditions(factor: float = 2.0) -> dict[str, sc.Scenario]:
    """nominal, realistic, and each realistic factor alone at ``factor`` times its level."""
    out = {"nominal": sc.NOMINAL, "realistic": sc.REALISTIC}
    for f in sc.FACTORS:
        out[f"{f} x{factor:g}"] = sc.REALISTIC.only(f).scaled(factor)
    return out


def condition(name: str) -> sc.Scenario:
    """A condition by name: ``nominal``, ``realistic``, ``realistic x3`` (every factor at 3x),
    ``mass x2`` (one realistic factor alone, scaled)."""
    base, _, scale = name.strip().partition(" x")
    if base in sc.SCENARIOS:
        scen = sc.get(base)
    elif base in sc.FACTORS:
        scen = sc.REALISTIC.only(base)
    else:
        raise ParameterError(
            f"unknown condition {name!r}: use nominal, realistic or one of "
            f"{', '.join(sc.FACTORS)}, optionally with ' x<scale>'"
        )
    if scale:
        try:
            k = float(scale)
        except ValueError as exc:
            raise ParameterError(f"bad scale in condition {name!r}") from exc
        scen = scen.scaled(k)
    return scen


__all__ = ["SWEEP_FACTORS", "condition", "conditions", "with_level"]
