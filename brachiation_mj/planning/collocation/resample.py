"""The collocation solution resampled to DT from the Hermite-Simpson interpolants.

theta'' is quadratic through the knot/midpoint/knot values, theta' its integral, theta the
integral of the quadratic through theta'; u is recomputed as the inverse dynamics of the
resampled (theta, theta', theta''), so the passive residual stays below ~1e-5 N m (tests).

The samples (:func:`sample_times`) are the control steps the simulation plays the swing at:
the motor envelope is judged there (:func:`.result.measure`).
"""

from __future__ import annotations

import numpy as np

from brachiation_mj.robot import dynamics
from brachiation_mj.robot.params import DT, PAPER_ROBOT, RobotParams


def resample(q, qd, qdd, T: float, dt: float = DT, robot: RobotParams = PAPER_ROBOT):
    """Hermite-Simpson interpolants at t = 0, dt, ..., T from the 2N+1 collocation points
    (for a T that is not a whole number of ``dt``: at the uniform step T / ceil(T / dt)).

    In interval k with tau = t - t_k in [0, h]: theta'' is the quadratic through (knot, mid,
    knot); theta' = theta'_k + its integral (cubic); theta = theta_k + the integral of the
    quadratic through theta' at (knot, mid, knot) (cubic). Both cubics pass through the next
    knot exactly (Simpson's rule is the collocation condition). Returns (t, q, qd, qdd, u),
    u = inverse dynamics of (q, qd, qdd), rows 2 and 3.
    """
    q, qd, qdd = (np.asarray(a, dtype=float) for a in (q, qd, qdd))
    M = q.shape[0]
    N = (M - 1) // 2
    h = T / N
    t = sample_times(T, dt)
    k = np.minimum((t / h).astype(int), N - 1)
    s = (t - k * h)[:, None]
    i0, im, i1 = 2 * k, 2 * k + 1, 2 * k + 2

    def integral(x, f):
        f0, fm, f1 = f[i0], f[im], f[i1]
        c1 = -3.0 * f0 + 4.0 * fm - f1
        c2 = 2.0 * f0 - 4.0 * fm + 2.0 * f1
        value = x[i0] + f0 * s + 0.5 * c1 * s**2 / h + c2 * s**3 / (3.0 * h**2)
        rate = f0 + c1 * s / h + c2 * s**2 / h**2
        return value, rate

    q_t, _ = integral(q, qd)
    qd_t, qdd_t = integral(qd, qdd)
    u = dynamics.inverse_dynamics(q_t, qd_t, qdd_t, robot)[:, 1:]
    return t, q_t, qd_t, qdd_t, u


def sample_times(T: float, dt: float = DT) -> np.ndarray:
    """The times (s) of the samples of a swing of ``T`` s: 0, dt, ..., T (a T off the ``dt``
    grid: the uniform step T / ceil(T / dt))."""
    n_steps = int(round(T / dt))
    if n_steps >= 1 and abs(n_steps * dt - T) <= 1e-9 * max(1.0, T):
        t = np.arange(n_steps + 1) * dt
        t[-1] = T
        return t
    n_steps = int(np.ceil(T / dt))
    return np.linspace(0.0, T, n_steps + 1)


__all__ = ["resample", "sample_times"]
