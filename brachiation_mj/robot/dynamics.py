"""The paper's equations of motion, eq. 2-9, as they must read (see docs/paper.md, "Equations of motion").

    U = A(theta) theta'' + W(theta, theta'),   U = (U1, U2, U3),  U1 = 0 (passive hook).

Everything here is in the paper's order (theta1, theta2, theta3), accepts any leading batch
shape ``(...)`` and is vectorized with numpy (no Python loop over the batch).
The five printed typos are kept, verbatim, in :mod:`brachiation_mj.robot.printed`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any, NamedTuple

import numpy as np

from brachiation_mj.errors import StateError
from brachiation_mj.robot.params import PAPER_ROBOT, RobotParams


def as_state(name: str, x, width: int = 3) -> np.ndarray:
    """``x`` as a float array whose last axis has ``width`` entries, all finite."""
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise StateError(f"{name} must be numeric, got {x!r}") from exc
    if arr.ndim == 0 or arr.shape[-1] != width:
        raise StateError(f"{name} must have shape (..., {width}), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise StateError(
            f"{name} has a non-finite entry {float(arr[tuple(bad)])!r} at index {tuple(int(i) for i in bad)}"
        )
    return arr


@dataclass(frozen=True)
class LumpedConstants:
    """The constant groups of eq. 2-9 (SI units), the one statement of how A and W combine
    the Table 2 parameters:

    h2 = m2 l1 a2, h3 = m3 l1 a3 (kg m^2), k2 = m2 a2^2 + I2, k3 = m3 a3^2 + I3 (kg m^2),
    G2 = g m2 a2, G3 = g m3 a3, GM = g (m0 l1 + m1 a1 + m2 l1 + m3 l1) (N m),
    a0 = m0 l1^2 + m1 a1^2 + I1 + m2 (l1^2 + a2^2) + I2 + m3 (l1^2 + a3^2) + I3 (kg m^2),
    mu1, mu2, mu3 (N m s/rad). Then A11 = a0 + 2 (h2 c23 + h3 c3), A12 = k2 + h2 c23,
    A13 = A12 + k3 + h3 c3, A22 = k2, A33 = k2 + k3.
    """

    h2: float
    h3: float
    k2: float
    k3: float
    G2: float
    G3: float
    GM: float
    a0: float
    mu1: float
    mu2: float
    mu3: float


@lru_cache(maxsize=32)
def lumped_constants(params: RobotParams = PAPER_ROBOT) -> LumpedConstants:
    """:class:`LumpedConstants` of ``params`` (plain floats: usable with numpy or CasADi)."""
    p = params
    return LumpedConstants(
        h2=p.m2 * p.l1 * p.a2,
        h3=p.m3 * p.l1 * p.a3,
        k2=p.m2 * p.a2**2 + p.I2,
        k3=p.m3 * p.a3**2 + p.I3,
        G2=p.g * p.m2 * p.a2,
        G3=p.g * p.m3 * p.a3,
        GM=p.g * (p.m0 * p.l1 + p.m1 * p.a1 + p.m2 * p.l1 + p.m3 * p.l1),
        a0=(
            p.m0 * p.l1**2
            + p.m1 * p.a1**2
            + p.I1
            + p.m2 * (p.l1**2 + p.a2**2)
            + p.I2
            + p.m3 * (p.l1**2 + p.a3**2)
            + p.I3
        ),
        mu1=p.mu1,
        mu2=p.mu2,
        mu3=p.mu3,
    )


def shoulder_inertias(params: RobotParams = PAPER_ROBOT) -> tuple[float, float]:
    """(J2, J3) (kg m^2): link 2 about the shoulder, J2 = A22 = m2 a2^2 + I2, and link 2 with
    the body, J3 = A33 = J2 + m3 a3^2 + I3 (eq. 2-9's constant diagonal entries)."""
    c = lumped_constants(params)
    return c.k2, c.k2 + c.k3


def mass_matrix_entries(t2, t3, params: RobotParams = PAPER_ROBOT, cos=np.cos):
    """(A11, A12, A13, A22, A33) of eq. 2-9, elementwise; A21 = A12, A31 = A13, A23 = A32 = A22.

    The one statement of A in the project (constants from :func:`lumped_constants`): ``cos``
    is numpy's here, CasADi's in :mod:`brachiation_mj.planning.collocation.symbolic`.

    The entries::

        A11 = m0 l1^2 + m1 a1^2 + I1 + m2 (l1^2 + a2^2 + 2 l1 a2 c23) + I2
              + m3 (l1^2 + a3^2 + 2 l1 a3 c3) + I3
        A12 = A21 = m2 (a2^2 + l1 a2 c23) + I2
        A13 = A31 = m2 (a2^2 + l1 a2 c23) + I2 + m3 (a3^2 + l1 a3 c3) + I3
        A22 = A23 = A32 = m2 a2^2 + I2
        A33 = m2 a2^2 + I2 + m3 a3^2 + I3
    """
    p = params
    c = lumped_constants(p)
    c23 = cos(t2 + t3)
    c3 = cos(t3)
    k2, k3 = c.k2, c.k3  # link 2, link 3 about the shoulder
    a11 = (
        p.m0 * p.l1**2
        + p.m1 * p.a1**2
        + p.I1
        + p.m2 * (p.l1**2 + p.a2**2 + 2.0 * p.l1 * p.a2 * c23)
        + p.I2
        + p.m3 * (p.l1**2 + p.a3**2 + 2.0 * p.l1 * p.a3 * c3)
        + p.I3
    )
    a12 = k2 + c.h2 * c23
    a13 = a12 + k3 + c.h3 * c3
    return a11, a12, a13, k2, k2 + k3


def bias_force_entries(t1, t2, t3, w1, w2, w3, params: RobotParams = PAPER_ROBOT, sin=np.sin):
    """(W1, W2, W3) of eq. 2-9, elementwise (w = theta'); the one statement of W, with
    phi2 = th1 + th2 + th3, phi3 = th1 + th3::

        W1 = -m2 l1 a2 (2 w1 + w2 + w3)(w2 + w3) s23 - m3 l1 a3 (2 w1 w3 + w3^2) s3
             + g [(m0 l1 + m1 a1 + m2 l1 + m3 l1) sin th1 + m2 a2 sin phi2 + m3 a3 sin phi3] + mu1 w1
        W2 = m2 l1 a2 w1^2 s23 + m2 g a2 sin phi2 + mu2 w2
        W3 = m2 l1 a2 w1^2 s23 + m3 l1 a3 w1^2 s3 + m2 g a2 sin phi2 + m3 g a3 sin phi3 + mu3 w3
    """
    c = lumped_constants(params)
    s23 = sin(t2 + t3)
    s3 = sin(t3)
    g2 = c.G2 * sin(t1 + t2 + t3)
    g3 = c.G3 * sin(t1 + t3)
    h2, h3 = c.h2, c.h3
    W1 = (
        -h2 * (2.0 * w1 + w2 + w3) * (w2 + w3) * s23
        - h3 * (2.0 * w1 * w3 + w3**2) * s3
        + c.GM * sin(t1)
        + g2
        + g3
        + c.mu1 * w1
    )
    W2 = h2 * w1**2 * s23 + g2 + c.mu2 * w2
    W3 = h2 * w1**2 * s23 + h3 * w1**2 * s3 + g2 + g3 + c.mu3 * w3
    return W1, W2, W3


def mass_matrix(q, params: RobotParams = PAPER_ROBOT) -> np.ndarray:
    """A(theta) of eq. 2-9 (:func:`mass_matrix_entries`), shape (..., 3, 3), symmetric
    positive definite."""
    q = as_state("q", q)
    a11, a12, a13, a22, a33 = mass_matrix_entries(q[..., 1], q[..., 2], params)
    A = np.empty(q.shape[:-1] + (3, 3))
    A[..., 0, 0] = a11
    A[..., 0, 1] = A[..., 1, 0] = a12
    A[..., 0, 2] = A[..., 2, 0] = a13
    A[..., 1, 1] = a22
    A[..., 1, 2] = A[..., 2, 1] = a22
    A[..., 2, 2] = a33
    return A


def bias_forces(q, qd, params: RobotParams = PAPER_ROBOT) -> np.ndarray:
    """W(theta, theta') of eq. 2-9 (:func:`bias_force_entries`), shape (..., 3): Coriolis,
    centrifugal, gravity and friction torques."""
    q = as_state("q", q)
    qd = as_state("qd", qd)
    W = np.empty(np.broadcast_shapes(q.shape, qd.shape))
    W[..., 0], W[..., 1], W[..., 2] = bias_force_entries(
        q[..., 0], q[..., 1], q[..., 2], qd[..., 0], qd[..., 1], qd[..., 2], params
    )
    return W


def _full_torque(u) -> np.ndarray:
    """(U2, U3) -> (0, U2, U3); (U1, U2, U3) passes through."""
    u = np.asarray(u, dtype=float)
    if u.ndim >= 1 and u.shape[-1] == 2:
        u = as_state("u", u, width=2)
        return np.concatenate([np.zeros(u.shape[:-1] + (1,)), u], axis=-1)
    return as_state("u", u, width=3)


def forward_dynamics(q, qd, u, params: RobotParams = PAPER_ROBOT) -> np.ndarray:
    """theta'' = A^-1 (U - W) with U = (0, U2, U3) for ``u`` of shape (..., 2).

    ``u`` of shape (..., 3) is taken as (U1, U2, U3), U1 an external torque at the hook.
    """
    A = mass_matrix(q, params)
    rhs = _full_torque(u) - bias_forces(q, qd, params)
    A, rhs = np.broadcast_arrays(A, rhs[..., None])
    return np.linalg.solve(A, rhs)[..., 0]


def inverse_dynamics(q, qd, qdd, params: RobotParams = PAPER_ROBOT) -> np.ndarray:
    """(U1, U2, U3) = A theta'' + W (eq. 2-9); shape (..., 3). U1 is the hook torque needed."""
    qdd = as_state("qdd", qdd)
    A = mass_matrix(q, params)
    return np.einsum("...ij,...j->...i", A, qdd) + bias_forces(q, qd, params)


def theta1_acceleration(q, qd, qdd2, qdd3, params: RobotParams = PAPER_ROBOT) -> np.ndarray:
    """Eq. 3-1: theta1'' = (-W1 - A12 theta2T'' - A13 theta3T'') / A11, shape (...)."""
    A = mass_matrix(q, params)
    W = bias_forces(q, qd, params)
    qdd2 = np.asarray(qdd2, dtype=float)
    qdd3 = np.asarray(qdd3, dtype=float)
    return (-W[..., 0] - A[..., 0, 1] * qdd2 - A[..., 0, 2] * qdd3) / A[..., 0, 0]


class Eq31Terms(NamedTuple):
    """Eq. 3-1 for given link-2/3 motion, as theta1'' = al theta1' + be + ga sin th1 + de cos th1.

    A and W1 are affine in theta1', sin theta1 and cos theta1 once theta2, theta3 and their
    rates are fixed (the paper's method: link 2 and 3 follow their profiles), so one RK4 stage
    of link 1 costs two trig calls. The other fields are reused by eqs. 3-2/3-3
    (:func:`shoulder_torques_from_terms`).
    """

    al: Any
    be: Any
    ga: Any
    de: Any
    c3: Any
    s3: Any
    c23: Any
    s23: Any
    h2s23: Any
    a12: Any
    a13: Any
    a2: Any
    a3: Any
    w2: Any
    w3: Any
    h3s3: Any


def theta1_acceleration_terms(trig2, trig3, rates, accelerations, params: RobotParams = PAPER_ROBOT) -> Eq31Terms:
    """:class:`Eq31Terms` from ``trig2`` = (cos, sin) of theta2, ``trig3`` = (cos, sin) of
    theta3, the ``rates`` (w2, w3) and ``accelerations`` (a2, a3) of theta2, theta3;
    elementwise (numpy arrays broadcast, or CasADi expressions).

    With X = G2 cos th2 + G3, Y = G2 sin th2 (:class:`LumpedConstants`) and
    D = A11 = a0 + 2 (h2 c23 + h3 c3):
    al = -(mu1 - 2 (h2 s23 (w2 + w3) + h3 s3 w3)) / D,
    be = -(A12 a2 + A13 a3 - h2 s23 (w2 + w3)^2 - h3 s3 w3^2) / D,
    ga = -(GM + X c3 - Y s3) / D, de = -(Y c3 + X s3) / D.
    """
    (c2, s2), (c3, s3) = trig2, trig3
    w2, w3 = rates
    a2, a3 = accelerations
    c = lumped_constants(params)
    X = c.G2 * c2 + c.G3
    Y = c.G2 * s2
    c23 = c2 * c3 - s2 * s3
    s23 = s2 * c3 + c2 * s3
    h2c23 = c.h2 * c23
    h2s23 = c.h2 * s23
    h3c3 = c.h3 * c3
    h3s3 = c.h3 * s3
    w23 = w2 + w3
    a12 = c.k2 + h2c23
    a13 = a12 + c.k3 + h3c3
    inv = -1.0 / (c.a0 + 2.0 * (h2c23 + h3c3))
    p23 = h2s23 * w23
    p3 = h3s3 * w3
    al = inv * (c.mu1 - 2.0 * (p23 + p3))
    be = inv * (a12 * a2 + a13 * a3 - p23 * w23 - p3 * w3)
    ga = inv * (c.GM + X * c3 - Y * s3)
    de = inv * (Y * c3 + X * s3)
    return Eq31Terms(al, be, ga, de, c3, s3, c23, s23, h2s23, a12, a13, a2, a3, w2, w3, h3s3)


def shoulder_torques_from_terms(terms: Eq31Terms, s1, c1, w1, acc1, params: RobotParams = PAPER_ROBOT):
    """Eqs. 3-2/3-3, (U2, U3), from :func:`theta1_acceleration_terms` and link 1's sin, cos,
    rate and acceleration; equal to :func:`shoulder_torques` (the angle sums expanded)."""
    c = lumped_constants(params)
    t = terms
    # m2 g a2 sin(th1 + th2 + th3) and m3 g a3 sin(th1 + th3) by the angle-sum formula.
    g2 = c.G2 * (s1 * t.c23 + c1 * t.s23)
    g3 = c.G3 * (s1 * t.c3 + c1 * t.s3)
    cw = w1 * w1
    common = t.h2s23 * cw + g2
    u2 = t.a12 * acc1 + c.k2 * (t.a2 + t.a3) + common + c.mu2 * t.w2
    u3 = t.a13 * acc1 + c.k2 * t.a2 + (c.k2 + c.k3) * t.a3 + common + t.h3s3 * cw + g3 + c.mu3 * t.w3
    return u2, u3


def shoulder_torques(q, qd, qdd, params: RobotParams = PAPER_ROBOT) -> np.ndarray:
    """Eqs. 3-2 and 3-3, shape (..., 2):

    U2 = A21 theta1'' + A22 theta2T'' + A23 theta3T'' + W2
    U3 = A31 theta1'' + A32 theta2T'' + A33 theta3T'' + W3
    """
    return inverse_dynamics(q, qd, qdd, params)[..., 1:]


def kinetic_energy(q, qd, params: RobotParams = PAPER_ROBOT) -> np.ndarray:
    """T = 1/2 theta'^T A theta' (J), shape (...)."""
    qd = as_state("qd", qd)
    A = mass_matrix(q, params)
    return 0.5 * np.einsum("...i,...ij,...j->...", qd, A, qd)


def potential_energy(q, params: RobotParams = PAPER_ROBOT) -> np.ndarray:
    """V = g sum_i m_i y_i with the COM heights of eqs. 2-2, 2-4, 2-6, 2-8 (J), zero at the bar."""
    q = as_state("q", q)
    p = params
    c1 = np.cos(q[..., 0])
    y0 = -p.l1 * c1
    y1 = -p.a1 * c1
    y2 = y0 - p.a2 * np.cos(q[..., 0] + q[..., 1] + q[..., 2])
    y3 = y0 - p.a3 * np.cos(q[..., 0] + q[..., 2])
    return p.g * (p.m0 * y0 + p.m1 * y1 + p.m2 * y2 + p.m3 * y3)


def total_energy(q, qd, params: RobotParams = PAPER_ROBOT) -> np.ndarray:
    """Kinetic plus potential energy (J)."""
    return kinetic_energy(q, qd, params) + potential_energy(q, params)


def rk4_step(q, qd, u, dt: float, params: RobotParams = PAPER_ROBOT):
    """One classic Runge-Kutta step of eq. 2-9 with the torque ``u`` held over the step."""

    def f(x, v):
        return v, forward_dynamics(x, v, u, params)

    k1q, k1v = f(q, qd)
    k2q, k2v = f(q + 0.5 * dt * k1q, qd + 0.5 * dt * k1v)
    k3q, k3v = f(q + 0.5 * dt * k2q, qd + 0.5 * dt * k2v)
    k4q, k4v = f(q + dt * k3q, qd + dt * k3v)
    q_next = q + dt / 6.0 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q)
    qd_next = qd + dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
    return q_next, qd_next


def simulate(q0, qd0, u, dt: float, params: RobotParams = PAPER_ROBOT):
    """Integrate eq. 2-9 by RK4 with the zero-order-hold torques ``u`` (nstep, ..., 2).

    Returns (q, qd), each of shape (nstep + 1, ..., 3), starting with (q0, qd0).
    """
    q = as_state("q0", q0)
    qd = as_state("qd0", qd0)
    u = np.asarray(u, dtype=float)
    qs = [q]
    qds = [qd]
    for k in range(u.shape[0]):
        q, qd = rk4_step(q, qd, u[k], dt, params)
        qs.append(q)
        qds.append(qd)
    return np.stack(qs), np.stack(qds)
