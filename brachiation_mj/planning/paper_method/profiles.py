"""Steps 2 and 3 of the paper's section 3: link 2's fixed profile theta2T(t) and link 3's
cubic spline theta3T(t) through K via points (linear in its knot values: theta3T = B(t) knots).
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline

from brachiation_mj.checks import check_choice, check_int, check_positive
from brachiation_mj.errors import StateError
from brachiation_mj.robot.params import FINAL_POSTURE, INITIAL_POSTURE, SWING_TIME

THETA2_PROFILES = ("quintic", "constant")
SPLINE_BCS = ("natural", "clamped")


def check_K(K) -> int:
    """The number of via points as an int >= 1, else ParameterError."""
    return check_int("K (number of via points)", K, low=1)


def via_batch(via_points) -> np.ndarray:
    """Via points as a float array (n, K), finite; a 1-D array is one candidate."""
    try:
        v = np.array(via_points, dtype=float)
    except (TypeError, ValueError) as exc:
        raise StateError(f"via points must be numeric, got {via_points!r}") from exc
    if v.ndim == 1:
        v = v[None, :]
    if v.ndim != 2 or v.shape[1] < 1 or v.shape[0] < 1:
        raise StateError(f"via points must have shape (K,) or (n, K) with K >= 1, got {v.shape}")
    if not np.all(np.isfinite(v)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(v))[0])
        raise StateError(f"via points have a non-finite entry {v[bad]!r} at index {bad}")
    return v


# --------------------------------------------------------------------------- profiles


def theta2T(
    t, T: float = SWING_TIME, profile: str = "quintic", start: float = INITIAL_POSTURE[1], end: float = FINAL_POSTURE[1]
):
    """Link 2's fixed profile (step 2): (theta2, theta2', theta2'') at times ``t`` in [0, T].

    ``"quintic"``: theta2 = start + (end - start) (10 s^3 - 15 s^4 + 6 s^5), s = t / T,
    zero velocity and acceleration at both ends. ``"constant"``: constant velocity
    (end - start) / T, zero acceleration (it starts and ends moving).
    """
    check_choice("theta2 profile", profile, THETA2_PROFILES)
    T = check_positive("T", T)
    t = np.asarray(t, dtype=float)
    s = t / T
    d = end - start
    if profile == "quintic":
        pos = start + d * s**3 * (10.0 - 15.0 * s + 6.0 * s**2)
        vel = d / T * 30.0 * s**2 * (1.0 - s) ** 2
        acc = d / T**2 * 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s)
    else:
        pos = start + d * s
        vel = np.full_like(s, d / T)
        acc = np.zeros_like(s)
    return pos, vel, acc


def via_times(T: float, K: int) -> np.ndarray:
    """Knot times of theta3T: 0, K via times equally spaced, T; shape (K+2,)."""
    return np.linspace(0.0, float(T), check_K(K) + 2)


def theta3_basis(t, T: float, K: int, bc: str = "natural"):
    """Spline basis (B, B', B''), each (len(t), K+2): theta3T^(n)(t) = B^(n) @ knot values.

    Column j is the cubic spline (end conditions ``bc``) through the j-th unit vector at the
    knot times :func:`via_times`; the spline is linear in the knot values.
    """
    check_choice("spline end condition", bc, SPLINE_BCS)
    knots = via_times(T, K)
    spline = CubicSpline(knots, np.eye(knots.size), axis=0, bc_type=bc)
    t = np.asarray(t, dtype=float)
    return spline(t), spline(t, 1), spline(t, 2)


def theta3T(
    t,
    via_points,
    T: float = SWING_TIME,
    bc: str = "natural",
    start: float = INITIAL_POSTURE[2],
    end: float = FINAL_POSTURE[2],
):
    """Link 3's spline target (step 3): (theta3, theta3', theta3'') at ``t``.

    ``via_points`` (K,) gives one profile of shape t.shape; (n, K) gives (n,) + t.shape.
    """
    v = via_batch(via_points)
    single = np.ndim(via_points) == 1
    knots = np.concatenate([np.full((v.shape[0], 1), start), v, np.full((v.shape[0], 1), end)], 1)
    t = np.asarray(t, dtype=float)
    B = theta3_basis(t.ravel(), T, v.shape[1], bc)
    out = tuple((knots @ b.T).reshape((v.shape[0],) + t.shape) for b in B)
    return tuple(o[0] for o in out) if single else out


__all__ = ["SPLINE_BCS", "THETA2_PROFILES", "check_K", "via_batch", "theta2T", "theta3T", "theta3_basis", "via_times"]
