"""The shared validation helpers and the progress type."""

from __future__ import annotations

import math

import numpy as np
import pytest

from brachiation_mj import checks as C
from brachiation_mj.errors import ParameterError


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, "1", None, True, [1.0]])
def test_check_number_rejects_non_finite_and_non_numbers(bad):
    with pytest.raises(ParameterError, match=r"^x must be a finite number, got "):
        C.check_number("x", bad)


def test_check_number_bounds_name_the_value():
    assert C.check_number("x", 2, low=1, high=3) == 2.0
    assert isinstance(C.check_number("x", np.float32(2.5)), float)
    with pytest.raises(ParameterError, match=r"x must be >= 1, got 0.5"):
        C.check_number("x", 0.5, low=1)
    with pytest.raises(ParameterError, match=r"x must be < 3, got 3"):
        C.check_number("x", 3, high=3, high_open=True)
    with pytest.raises(ParameterError, match=r"T must be > 0, got 0.0"):
        C.check_positive("T", 0.0)
    assert C.check_nonnegative("mu", 0.0) == 0.0
    with pytest.raises(ParameterError, match=r"mu must be >= 0, got -1e-09"):
        C.check_nonnegative("mu", -1e-9)


@pytest.mark.parametrize("bad", [1.0, True, "3", None, np.float64(2.0)])
def test_check_int_rejects_non_integers(bad):
    with pytest.raises(ParameterError, match=r"^n must be an integer, got "):
        C.check_int("n", bad)


def test_check_int_bounds_and_seed():
    assert C.check_int("n", np.int64(4), low=1) == 4
    with pytest.raises(ParameterError, match=r"episodes must be >= 1, got 0"):
        C.check_int("episodes", 0, low=1)
    with pytest.raises(ParameterError, match=r"seed must be >= 0, got -1"):
        C.check_seed("seed", -1)
    assert C.check_seed("seed", 2**32 - 1) == 4294967295 == C.MAX_SEED
    with pytest.raises(ParameterError, match=r"seed must be <= 4294967295, got 4294967296"):
        C.check_seed("seed", 2**32)
    assert C.check_episode_seeds(7, 3) == (7, 3)
    assert C.check_episode_seeds(2**32 - 3, 3) == (2**32 - 3, 3)
    with pytest.raises(
        ParameterError,
        match=r"--seed 4294967294 with --episodes 3 would use seeds up to "
        r"4294967296, above 4294967295",
    ):
        C.check_episode_seeds(2**32 - 2, 3)
    with pytest.raises(ParameterError, match=r"--episodes must be >= 1, got 0"):
        C.check_episode_seeds(0, 0)


def test_check_T_range_names_the_value():
    assert C.check_T_range((0.5, 0.9)) == (0.5, 0.9) and C.check_T_range(np.array([1, 2])) == (1.0, 2.0)
    for bad, message in (
        (0.5, r"T_range must be a pair \(lo, hi\) of seconds, got 0.5"),
        (("a", "b"), r"must be a pair \(lo, hi\) of seconds, got \('a', 'b'\)"),
        ((0.5, 0.6, 0.7), "must be a pair"),
        ((0.9, 0.5), r"T_range must be 0 < lo < hi, both finite, got \(0.9, 0.5\)"),
        ((0.0, 0.5), "0 < lo < hi"),
        ((0.5, float("inf")), "both finite"),
    ):
        with pytest.raises(ParameterError, match=message):
            C.check_T_range(bad)


def test_check_choice_lists_the_options():
    assert C.check_choice("style", "stick", ("stick", "realistic")) == "stick"
    with pytest.raises(ParameterError, match=r"style must be one of stick, realistic; got 'fancy'"):
        C.check_choice("style", "fancy", ("stick", "realistic"))


def test_progress_reports_and_tqdm_adapter():
    seen = []
    C.report(lambda d, t, w: seen.append((d, t, w)), 2, 5, "stage")
    C.report(None, 1, 1)  # no callback: nothing happens
    assert seen == [(2, 5, "stage")]

    class Bar:
        total, n, postfix = None, 0, ""

        def update(self, k):
            self.n += k

        def set_postfix_str(self, s, refresh):
            self.postfix = s
            self.drawn.append(("postfix", s))

        def refresh(self):
            self.drawn.append(("refresh", self.postfix))

    bar = Bar()
    bar.drawn = []
    p = C.tqdm_progress(bar)
    p(3, 10, "a")
    p(7, 10, "b")
    assert (bar.n, bar.total, bar.postfix) == (7, 10, "b")
    # a new stage with no new count is drawn at once; the same stage again draws nothing
    p(7, 10, "planning")
    p(7, 10, "planning")
    assert bar.drawn == [("postfix", "a"), ("postfix", "b"), ("postfix", "planning"), ("refresh", "planning")]


def test_check_choices_takes_one_name_or_several_and_refuses_none():
    assert C.check_choices("controller", "pd", ("pd", "tvlqr")) == ("pd",)
    assert C.check_choices("controller", ["tvlqr", "pd"], ("pd", "tvlqr")) == ("tvlqr", "pd")  # in the order given
    with pytest.raises(ParameterError, match=r"^controller must be one of pd, tvlqr; got 'mpc'$"):
        C.check_choices("controller", ("pd", "mpc"), ("pd", "tvlqr"))
    with pytest.raises(ParameterError, match=r"^no controller given$"):
        C.check_choices("controller", (), ("pd", "tvlqr"))
