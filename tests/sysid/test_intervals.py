"""Intervals of fits with correlated residuals: on a linear regression with AR(1) noise the 95 %
intervals cover the truth in 95 % of draws (where the white-noise formula covers far fewer), and
the prior's uncertainty is carried into the fitted parameters."""

from __future__ import annotations

import numpy as np
import pytest

from brachiation_mj.errors import ParameterError
from brachiation_mj.sysid import intervals

N = 2000
T = np.arange(N)
#: Smooth regressors, as the identification Jacobian's columns are: a constant, two sines, a trend.
X = np.stack([np.ones(N), np.sin(2 * np.pi * T / 400), np.cos(2 * np.pi * T / 170), T / N], axis=1)
BETA = np.array([1.0, -2.0, 0.5, 3.0])


def ar1(rng, rho: float) -> np.ndarray:
    w = rng.normal(size=N)
    e = np.empty(N)
    e[0] = w[0] / np.sqrt(1 - rho**2)
    for k in range(1, N):
        e[k] = rho * e[k - 1] + w[k]
    return e


def coverage(rho: float, reps: int, seed: int) -> tuple[float, float]:
    """Share of (draw, coefficient) pairs whose interval covers the truth: sandwich, white formula."""
    rng = np.random.default_rng(seed)
    hac = white = 0
    for _ in range(reps):
        y = X @ BETA + ar1(rng, rho)
        b = np.linalg.lstsq(X, y, rcond=None)[0]
        r = y - X @ b
        h = intervals.half_widths(intervals.covariance([(X, r, 1)]))
        hac += int(np.sum(np.abs(b - BETA) <= h))
        s2 = r @ r / (N - X.shape[1])
        hw = 1.959964 * np.sqrt(s2 * np.diag(np.linalg.inv(X.T @ X)))
        white += int(np.sum(np.abs(b - BETA) <= hw))
    return hac / (reps * BETA.size), white / (reps * BETA.size)


@pytest.mark.parametrize("rho", [0.0, 0.5, 0.8])
def test_ar1_residuals_are_covered_95_percent(rho):
    """400 draws x 4 coefficients: the binomial sd of the share is 0.5 %; the band is +-2 %."""
    hac, white = coverage(rho, reps=400, seed=7)
    assert 0.93 <= hac <= 0.97
    if rho >= 0.5:
        assert white < 0.85  # the white-noise formula is too narrow


def test_white_residuals_give_the_usual_intervals():
    rng = np.random.default_rng(3)
    y = X @ BETA + rng.normal(size=N)
    b = np.linalg.lstsq(X, y, rcond=None)[0]
    r = y - X @ b
    usual = r @ r / (N - 4) * np.linalg.inv(X.T @ X)
    np.testing.assert_allclose(np.diag(intervals.covariance([(X, r, 1)])), np.diag(usual), rtol=0.2)


def test_independent_logs_add_their_information():
    rng = np.random.default_rng(4)
    r1, r2 = rng.normal(size=N), rng.normal(size=N)
    one = intervals.covariance([(X, r1, 1)])
    two = intervals.covariance([(X, r1, 1), (X, r2, 1)])
    np.testing.assert_allclose(np.diag(two), np.diag(one) / 2, rtol=0.25)


def test_channels_of_a_sample_form_one_score():
    J = np.arange(12.0).reshape(6, 2)  # 3 samples x 2 channels
    r = np.array([1.0, 2.0, 0.0, 1.0, -1.0, 1.0])
    expected = [J[0] * 1 + J[1] * 2, J[3], -J[4] + J[5]]
    np.testing.assert_allclose(intervals.scores_of(J, r, 2), expected)
    with pytest.raises(ParameterError, match="do not fit 4 channels"):
        intervals.scores_of(J, r, 4)


def test_prior_uncertainty_moves_the_fit_as_the_fixed_parameter_does():
    """y = x a + u c with c fixed at its prior: an error dc of the prior moves the fitted a by
    -dc (u . x) / (x . x); its variance is carried with the prior's sd."""
    rng = np.random.default_rng(5)
    x = X[:, [1]]
    u = X[:, [1]] * 0.5 + X[:, [3]]
    r = rng.normal(scale=1e-9, size=N)  # a nearly perfect fit: the prior is all the uncertainty
    cov = intervals.covariance([(x, r, 1)], [u], np.array([0.2]))
    g = float(u[:, 0] @ x[:, 0] / (x[:, 0] @ x[:, 0]))
    assert cov[0, 0] == pytest.approx((0.2 * g) ** 2, rel=1e-6)
    assert intervals.half_widths(cov)[0] == pytest.approx(1.959964 * 0.2 * abs(g), rel=1e-5)


def test_bad_level_is_refused():
    with pytest.raises(ParameterError, match="level must be in"):
        intervals.half_widths(np.eye(2), level=1.5)
