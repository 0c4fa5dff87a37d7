"""Eq. 2-9 and eqs. 3-1 .. 3-3 exactly as the seed prints them, typos included.

Kept only so that :mod:`brachiation_mj.studies.crosscheck_equations` can show, term by term,
where the printed text is wrong. Never use these for simulation: :mod:`brachiation_mj.robot.dynamics` is right.

The printed differences (see docs/paper.md, "The five printed typos"):
1. eq. 2-9 multiplies A by theta' instead of theta'';
2. A12 and A21 have l1^2 where a2^2 belongs;
3. A13 and A31 have l1^2 where a2^2 and a3^2 belong, and A13 has l1 a3 c23 for l1 a2 c23;
4. W1's joint-lump gravity term has the sign -m0 g l1 sin(theta1);
5. eqs. 3-2 and 3-3 multiply A21 and A31 by theta1' instead of theta1''.
"""

from __future__ import annotations

import numpy as np

from brachiation_mj.robot.dynamics import as_state, mass_matrix
from brachiation_mj.robot.params import PAPER_ROBOT, RobotParams


def printed_mass_matrix(q, params: RobotParams = PAPER_ROBOT) -> np.ndarray:
    """A as printed (not symmetric: the printed A13 and A31 differ)."""
    q = as_state("q", q)
    p = params
    c23 = np.cos(q[..., 1] + q[..., 2])
    c3 = np.cos(q[..., 2])
    A = mass_matrix(q, params).copy()
    A[..., 0, 0] = (
        p.m0 * p.l1**2
        + p.m1 * p.a1**2
        + p.I1
        + p.m2 * (p.l1**2 + p.a2**2 + 2.0 * p.l1 * p.a2 * c23)
        + p.I2
        + p.m3 * (p.l1**2 + p.a3**2 + 2.0 * p.l1 * p.a3 * c3)
        + p.I3
    )
    A[..., 0, 1] = p.m2 * (p.l1**2 + p.l1 * p.a2 * c23) + p.I2
    A[..., 0, 2] = p.m2 * (p.l1**2 + p.l1 * p.a3 * c23) + p.I2 + p.m3 * (p.l1**2 + p.l1 * p.a3 * c3) + p.I3
    A[..., 1, 0] = p.m2 * (p.l1**2 + p.l1 * p.a2 * c23) + p.I2
    A[..., 1, 1] = p.m2 * p.a2**2 + p.I2
    A[..., 1, 2] = p.m2 * p.a2**2 + p.I2
    A[..., 2, 0] = p.m2 * (p.l1**2 + p.l1 * p.a2 * c23) + p.I2 + p.m3 * (p.l1**2 + p.l1 * p.a3 * c3) + p.I3
    A[..., 2, 1] = p.m2 * p.a2**2 + p.I2
    A[..., 2, 2] = p.m2 * p.a2**2 + p.I2 + p.m3 * p.a3**2 + p.I3
    return A


def printed_bias_forces(q, qd, params: RobotParams = PAPER_ROBOT) -> np.ndarray:
    """W as printed: W1 with -m0 g l1 sin(theta1); W2 and W3 as in
    :func:`~brachiation_mj.robot.dynamics.bias_forces`."""
    q = as_state("q", q)
    qd = as_state("qd", qd)
    p = params
    t1, t2, t3 = q[..., 0], q[..., 1], q[..., 2]
    w1, w2, w3 = qd[..., 0], qd[..., 1], qd[..., 2]
    s23 = np.sin(t2 + t3)
    s3 = np.sin(t3)
    W = np.empty(np.broadcast_shapes(q.shape, qd.shape))
    W[..., 0] = (
        -p.m2 * p.l1 * p.a2 * (2.0 * w1 + w2 + w3) * (w2 + w3) * s23
        - p.m3 * p.l1 * p.a3 * (2.0 * w1 * w3 + w3**2) * s3
        - p.m0 * p.g * p.l1 * np.sin(t1)
        + p.m1 * p.g * p.a1 * np.sin(t1)
        + p.m2 * p.g * (p.l1 * np.sin(t1) + p.a2 * np.sin(t1 + t2 + t3))
        + p.m3 * p.g * (p.l1 * np.sin(t1) + p.a3 * np.sin(t1 + t3))
        + p.mu1 * w1
    )
    W[..., 1] = p.m2 * p.l1 * p.a2 * w1**2 * s23 + p.m2 * p.g * p.a2 * np.sin(t1 + t2 + t3) + p.mu2 * w2
    W[..., 2] = (
        p.m2 * p.l1 * p.a2 * w1**2 * s23
        + p.m3 * p.l1 * p.a3 * w1**2 * s3
        + p.m2 * p.g * p.a2 * np.sin(t1 + t2 + t3)
        + p.m3 * p.g * p.a3 * np.sin(t1 + t3)
        + p.mu3 * w3
    )
    return W


def printed_eq_2_9(A, W, qd, qdd) -> np.ndarray:
    """U = A theta' + W as printed (A multiplies the velocity). ``qdd`` is ignored, as printed."""
    del qdd
    return np.einsum("...ij,...j->...i", A, qd) + W


def printed_eq_3_1(A, W, qdd) -> np.ndarray:
    """theta1'' = (-W1 - A12 theta2T'' - A13 theta3T'') / A11 as printed (this one is right)."""
    return (-W[..., 0] - A[..., 0, 1] * qdd[..., 1] - A[..., 0, 2] * qdd[..., 2]) / A[..., 0, 0]


def printed_eq_3_2(A, W, qd, qdd) -> np.ndarray:
    """U2 = A21 theta1' + A22 theta2T'' + A23 theta3T'' + W2 as printed (theta1' for theta1'')."""
    return A[..., 1, 0] * qd[..., 0] + A[..., 1, 1] * qdd[..., 1] + A[..., 1, 2] * qdd[..., 2] + W[..., 1]


def printed_eq_3_3(A, W, qd, qdd) -> np.ndarray:
    """U3 = A31 theta1' + A32 theta2T'' + A33 theta3T'' + W3 as printed (theta1' for theta1'')."""
    return A[..., 2, 0] * qd[..., 0] + A[..., 2, 1] * qdd[..., 1] + A[..., 2, 2] * qdd[..., 2] + W[..., 2]
