"""The atlas's line (:mod:`brachiation_mj.planning.collocation.line`) against fixed-T solves."""

from __future__ import annotations

import pytest

from brachiation_mj.planning import collocation


@pytest.mark.slow
def test_line_verdicts_equal_the_fixed_T_verdicts_and_have_no_hole():
    """Hand 2 at X0 (window about 0.597-0.665 s): a line over 0.60-0.67 s gives each T the
    verdict solve(T) gives alone, feasible inside the window and infeasible above it, with no
    infeasible point between two feasible ones; every feasible swing has a margin >= 0 at the
    played samples."""
    Ts = [0.60, 0.63, 0.66, 0.67]
    pts = collocation.solve_line(Ts)
    window = collocation.solve("auto").window_s
    assert window is not None
    verdicts = [p.feasible for p in pts]
    assert [p.T for p in pts] == Ts
    for p in pts:
        alone = collocation.solve(p.T)
        assert p.feasible == alone.feasible == (window[0] <= p.T <= window[1]), p.T
        if p.feasible:
            assert p.envelope_margin_min_nm >= 0.0 and p.least_violation_nm is None
        else:
            assert p.least_violation_nm is not None and p.least_violation_nm > 0.0
    ok = [i for i, v in enumerate(verdicts) if v]
    assert ok and all(verdicts[ok[0] : ok[-1] + 1])  # no hole along T
    assert verdicts == [True, True, True, False]
