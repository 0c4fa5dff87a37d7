"""Confidence intervals of a least-squares fit whose residuals are correlated in time.

``mujoco.sysid.calculate_intervals`` takes the residuals as white noise of one variance: the
estimate's covariance is s^2 (J^T J)^-1. The residuals of a robot's log are not white: an
encoder's quantization error is a function of the angle, so while a joint moves slowly it
keeps its value over many samples, and a velocity filter or a delay interpolated between
samples smooths what is left. With correlated residuals s^2 (J^T J)^-1 is too narrow.

Here the covariance is the sandwich (heteroscedasticity and autocorrelation consistent, HAC)
H^-1 S H^-1 with H = J^T J and S the long-run covariance of the scores g_t = J_t^T r_t (one per
log sample: the sum over that sample's channels). S is estimated per log with the Bartlett
kernel (Newey-West) after prewhitening the scores with a first-order vector autoregression
(Andrews and Monahan), with Andrews' AR(1) plug-in bandwidth; the logs are independent, so
their S add. For white residuals this is s^2 H^-1 again (to first order).

The parameters left to the prior (those the logs do not determine, such as the masses) are
known only to the prior's accuracy, and each fitted parameter moves with them: to first order
by G = -H^-1 J^T J_u (J_u the residual's Jacobian with respect to them). With the prior's
standard deviations D, the covariance gains G D^2 G^T (the "consider" covariance of
estimation theory). The 95 % half-width is the normal quantile times the standard deviation.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import special

from brachiation_mj.errors import ParameterError

#: Largest prewhitening autoregression eigenvalue kept (``|rho| < 1``: the recoloring stays finite).
MAX_AR: float = 0.97


def bartlett_bandwidth(e: np.ndarray) -> float:
    """Andrews' plug-in bandwidth of the Bartlett kernel for the series ``e`` (n, p), each
    column approximated as AR(1): 1.1447 (alpha n)^(1/3)."""
    n = e.shape[0]
    num = den = 0.0
    for a in range(e.shape[1]):
        x = e[:, a]
        denom = float(x[:-1] @ x[:-1])
        if denom <= 0.0:
            continue
        rho = min(max(float(x[1:] @ x[:-1]) / denom, -MAX_AR), MAX_AR)
        s2 = float(np.mean((x[1:] - rho * x[:-1]) ** 2))
        num += 4 * rho**2 * s2**2 / ((1 - rho) ** 6 * (1 + rho) ** 2)
        den += s2**2 / (1 - rho) ** 4
    if den <= 0.0:
        return 1.0
    return max(1.0, 1.1447 * (num / den * n) ** (1.0 / 3.0))


def newey_west(e: np.ndarray, bandwidth: float) -> np.ndarray:
    """Bartlett-kernel long-run covariance ``sum_l (1 - |l| / bandwidth) Gamma_l`` of ``e`` (n, p),
    Gamma_l = sum_t e_{t+l} e_t^T (a sum over the series, not a mean)."""
    S = e.T @ e
    for lag in range(1, min(int(math.ceil(bandwidth)), e.shape[0])):
        w = 1.0 - lag / bandwidth
        if w <= 0.0:
            break
        G = e[lag:].T @ e[:-lag]
        S += w * (G + G.T)
    return S


def long_run_covariance(scores: np.ndarray) -> np.ndarray:
    """Long-run covariance (a sum over samples) of one log's scores (n, p): VAR(1)
    prewhitened, Bartlett with Andrews' bandwidth, recolored."""
    g = np.asarray(scores, dtype=float)
    if g.ndim != 2 or g.shape[0] < 3:
        raise ParameterError(f"scores must be (n >= 3, p), got shape {g.shape}")
    prev, now = g[:-1], g[1:]
    A = np.linalg.lstsq(prev, now, rcond=None)[0].T  # now ~ prev @ A.T
    u, s, vt = np.linalg.svd(A)
    A = u @ np.diag(np.minimum(s, MAX_AR)) @ vt
    e = now - prev @ A.T
    S_e = newey_west(e, bartlett_bandwidth(e))
    back = np.linalg.inv(np.eye(A.shape[0]) - A)
    return back @ S_e @ back.T


def scores_of(J: np.ndarray, r: np.ndarray, channels: int) -> np.ndarray:
    """Per-sample scores J_t^T r_t (n, p) of a log's Jacobian rows ``J`` (n * channels, p) and
    residual ``r`` (n * channels,), laid out sample by sample (all channels of a sample together)."""
    m, p = J.shape
    if m % channels or r.shape != (m,):
        raise ParameterError(f"a log's Jacobian {J.shape} and residual {r.shape} do not fit {channels} channels")
    return np.einsum("tcp,tc->tp", J.reshape(-1, channels, p), r.reshape(-1, channels))


def covariance(
    blocks: list[tuple[np.ndarray, np.ndarray, int]],
    fixed: list[np.ndarray] | None = None,
    fixed_sd: np.ndarray | None = None,
) -> np.ndarray:
    """Covariance of the fitted parameters (in the Jacobian's units).

    ``blocks``: per log, (its Jacobian rows, its residual, its channel count) at the optimum;
    ``fixed``: per log, the residual's Jacobian with respect to the parameters left to the prior
    and ``fixed_sd`` their standard deviations (same units), or None."""
    J = np.vstack([b[0] for b in blocks])
    H_inv = np.linalg.pinv(J.T @ J)
    S = sum(long_run_covariance(scores_of(*b)) for b in blocks)
    n = sum(b[1].size for b in blocks)
    p = J.shape[1]
    cov = H_inv @ S @ H_inv * (n / max(n - p, 1))
    if fixed is not None and fixed_sd is not None and len(fixed_sd):
        Ju = np.vstack(fixed)
        G = -H_inv @ (J.T @ Ju)
        cov = cov + G @ np.diag(np.asarray(fixed_sd, dtype=float) ** 2) @ G.T
    return cov


def half_widths(cov: np.ndarray, level: float = 0.95) -> np.ndarray:
    """Half-widths of the ``level`` intervals of a normal estimate with covariance ``cov``."""
    if not 0.0 < level < 1.0:
        raise ParameterError(f"level must be in (0, 1), got {level!r}")
    z = float(special.ndtri(0.5 + level / 2))
    return z * np.sqrt(np.maximum(np.diag(cov), 0.0))


__all__ = [
    "MAX_AR",
    "bartlett_bandwidth",
    "covariance",
    "half_widths",
    "long_run_covariance",
    "newey_west",
    "scores_of",
]
