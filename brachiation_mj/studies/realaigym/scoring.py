"""The protocol's scores, as the benchmark's ``benchmark_scores.py`` computes them.

- ``model``: the share of all its episodes (every parameter, every value) that succeed;
- ``velocity``, ``torque``: a level passes when the share of its repetitions that succeed is
  more than :data:`~.criteria.PASS_SHARE` (0.5); the score is the share of levels that pass;
- ``response``, ``delay``, ``pulses``: the share of episodes that succeed;
- overall: the mean of the six (the leaderboard weighs each 1/6).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np

from brachiation_mj.checks import check_choice
from brachiation_mj.errors import ParameterError
from brachiation_mj.studies.realaigym.criteria import CRITERIA, PASS_SHARE


def level_successes(successes) -> np.ndarray:
    """(levels, repetitions) successes -> whether each level passes (more than half succeed)."""
    s = np.asarray(successes, dtype=float)
    if s.ndim != 2 or s.size == 0:
        raise ParameterError(f"successes must be a non-empty (levels, repetitions) array, got shape {s.shape}")
    return np.mean(s, axis=1) > PASS_SHARE


def criterion_score(criterion: str, successes) -> float:
    """The score of ``criterion`` from its successes: for ``velocity``/``torque`` a (levels,
    repetitions) array; for the others any array of the episodes' successes."""
    check_choice("criterion", criterion, CRITERIA)
    if criterion in ("velocity", "torque"):
        return float(np.mean(level_successes(successes)))
    s = np.asarray(successes, dtype=float).ravel()
    if s.size == 0:
        raise ParameterError(f"no episodes for criterion {criterion!r}")
    return float(np.mean(s))


def overall(scores: Mapping[str, float]) -> float:
    """The mean of the criteria's scores (the leaderboard's final score when all six are there)."""
    if not scores:
        raise ParameterError("no scores to average")
    for name in scores:
        check_choice("criterion", name, CRITERIA)
    return float(np.mean(list(scores.values())))


def successes_by_level(records: Iterable, criterion: str, success: str = "grasped") -> np.ndarray:
    """The (levels, repetitions) success array of ``criterion`` from episode records (objects
    with ``criterion``, ``level_index``, ``repetition`` and the boolean attribute ``success``,
    e.g. ``grasped`` or ``first_attempt``; all parameters together for ``model``: its rows are
    (parameter, value) pairs)."""
    rows: dict[tuple, dict[int, bool]] = {}
    for r in records:
        if r.criterion == criterion:
            rows.setdefault((r.parameter, r.level_index), {})[r.repetition] = bool(getattr(r, success))
    if not rows:
        raise ParameterError(f"no episodes for criterion {criterion!r}")
    reps = max(len(v) for v in rows.values())
    out = np.zeros((len(rows), reps), dtype=bool)
    for i, key in enumerate(sorted(rows, key=lambda k: (k[0] or "", k[1]))):
        for j, ok in rows[key].items():
            out[i, j] = ok
    return out


__all__ = ["criterion_score", "level_successes", "overall", "successes_by_level"]
