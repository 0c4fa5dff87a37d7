"""The free three-link body in flight: no hand on any bar, the shoulders still driven.

Generalized coordinates (five, paper order after the position)::

    qf = (x, z, theta1, theta2, theta3)

(x, z) (m) is hook 1's tip (the pinned chain's pivot, link 1's end, x forward, z up), the angles
are the paper's (:mod:`brachiation_mj.robot.params`). The inputs are the shoulder torques
(U2, U3); no hook torque acts (U1 = 0) and there is no hook friction (mu1 does not enter:
it acts only while a hand holds a bar); the shoulder frictions mu2, mu3 do.

Derivation (Lagrange). With phi1 = th1, phi2 = th1 + th2 + th3, phi3 = th1 + th3 (the links'
absolute angles), d(phi) = (sin phi, -cos phi) and e(phi) = (cos phi, sin phi) = d'(phi), every
centre of mass is p + r_i(theta) with r_i the pinned chain's (eqs. 2-1 .. 2-8). The first
mass moment about hook 1 is

    S(theta) = sum_i m_i r_i = K1 d(phi1) + K2 d(phi2) + K3 d(phi3),
    K1 = m0 l1 + m1 a1 + m2 l1 + m3 l1,  K2 = m2 a2,  K3 = m3 a3   (kg m)

(K = GM / g, G2 / g, G3 / g of :class:`~brachiation_mj.robot.dynamics.LumpedConstants`). With
M = m0 + m1 + m2 + m3 and B = dS/dtheta (2 x 3)::

    B[:, 0] = K1 e1 + K2 e2 + K3 e3,   B[:, 1] = K2 e2,   B[:, 2] = K2 e2 + K3 e3,

the kinetic energy is ``T = 1/2 M |p'|^2 + p'^T B theta' + 1/2 theta'^T A theta'`` (A of eq. 2-9:
the pinned chain's kinetic energy about a fixed hook), the potential V = g (M z + S_z). The
cross terms of d/dt(dT/dtheta') and dT/dtheta in p' cancel (B's columns are a gradient), so::

    Mf(theta) qf'' + Wf(theta, theta') = (0, 0, 0, U2, U3)

    Mf = [[M I2, B], [B^T, A]]   (5 x 5, symmetric positive definite)
    Wf[0:2] = B' theta' + (0, M g) = -sum_i K_i w_i^2 d(phi_i) + (0, M g),
              w1 = th1', w2 = th1' + th2' + th3', w3 = th1' + th3'
    Wf[2:5] = W(theta, theta') of eq. 2-9 with mu1 = 0 (its Coriolis, gravity and mu2, mu3 terms)

The angular rows are the pinned chain's because A and the gravity torque g dS_z/dtheta are its;
the translational rows are Newton's law for the centre of mass, M (p + S/M)'' = (0, -M g).
Any leading batch shape ``(...)``; numpy, no loop over the batch.
"""

from __future__ import annotations

import numpy as np

from brachiation_mj.robot import dynamics
from brachiation_mj.robot.params import PAPER_ROBOT, RobotParams

#: Number of the free body's generalized coordinates (x, z, theta1, theta2, theta3).
NQ_FLIGHT: int = 5


def total_mass(params: RobotParams = PAPER_ROBOT) -> float:
    """M = m0 + m1 + m2 + m3 (kg)."""
    return params.m0 + params.m1 + params.m2 + params.m3


def mass_moments(params: RobotParams = PAPER_ROBOT) -> tuple[float, float, float]:
    """(K1, K2, K3) (kg m): each absolute link angle's share of the first mass moment about
    hook 1, K1 = m0 l1 + m1 a1 + (m2 + m3) l1, K2 = m2 a2, K3 = m3 a3."""
    p = params
    return p.m0 * p.l1 + p.m1 * p.a1 + p.m2 * p.l1 + p.m3 * p.l1, p.m2 * p.a2, p.m3 * p.a3


def _angles(q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t1, t2, t3 = q[..., 2], q[..., 3], q[..., 4]
    return t1, t1 + t2 + t3, t1 + t3


def coupling(q, params: RobotParams = PAPER_ROBOT) -> np.ndarray:
    """B(theta) = dS/dtheta (kg m), shape (..., 2, 3): how the angles' rates move the centre of
    mass (the off-diagonal block of :func:`mass_matrix`); ``q`` of shape (..., 5)."""
    q = dynamics.as_state("q", q, width=NQ_FLIGHT)
    K1, K2, K3 = mass_moments(params)
    p1, p2, p3 = _angles(q)
    e1 = np.stack([np.cos(p1), np.sin(p1)], axis=-1)
    e2 = np.stack([np.cos(p2), np.sin(p2)], axis=-1)
    e3 = np.stack([np.cos(p3), np.sin(p3)], axis=-1)
    col2 = K2 * e2
    col3 = col2 + K3 * e3
    col1 = col3 + K1 * e1
    return np.stack([col1, col2, col3], axis=-1)


def mass_matrix(q, params: RobotParams = PAPER_ROBOT) -> np.ndarray:
    """Mf(theta) = [[M I, B], [B^T, A]] (see the module docstring), shape (..., 5, 5)."""
    q = dynamics.as_state("q", q, width=NQ_FLIGHT)
    B = coupling(q, params)
    A = dynamics.mass_matrix(q[..., 2:], params)
    out = np.zeros(q.shape[:-1] + (NQ_FLIGHT, NQ_FLIGHT))
    out[..., 0, 0] = out[..., 1, 1] = total_mass(params)
    out[..., :2, 2:] = B
    out[..., 2:, :2] = np.swapaxes(B, -1, -2)
    out[..., 2:, 2:] = A
    return out


def bias_forces(q, qd, params: RobotParams = PAPER_ROBOT) -> np.ndarray:
    """Wf(theta, theta') (N, N, N m, N m, N m), shape (..., 5): the centre of mass's centripetal
    terms and weight, then eq. 2-9's W without the hook friction (see the module docstring)."""
    q = dynamics.as_state("q", q, width=NQ_FLIGHT)
    qd = dynamics.as_state("qd", qd, width=NQ_FLIGHT)
    q, qd = np.broadcast_arrays(q, qd)
    K1, K2, K3 = mass_moments(params)
    p1, p2, p3 = _angles(q)
    w1 = qd[..., 2]
    w2 = w1 + qd[..., 3] + qd[..., 4]
    w3 = w1 + qd[..., 4]
    out = np.empty(q.shape)
    # B' theta' = -sum K_i w_i^2 d(phi_i), d = (sin, -cos)
    out[..., 0] = -(K1 * w1**2 * np.sin(p1) + K2 * w2**2 * np.sin(p2) + K3 * w3**2 * np.sin(p3))
    out[..., 1] = K1 * w1**2 * np.cos(p1) + K2 * w2**2 * np.cos(p2) + K3 * w3**2 * np.cos(p3)
    out[..., 1] += total_mass(params) * params.g
    out[..., 2:] = dynamics.bias_forces(q[..., 2:], qd[..., 2:], params.replace(mu1=0.0))
    return out


def generalized_forces(u) -> np.ndarray:
    """(0, 0, 0, U2, U3) from the shoulder torques ``u`` = (U2, U3) (N m), shape (..., 5)."""
    u = dynamics.as_state("u", u, width=2)
    out = np.zeros(u.shape[:-1] + (NQ_FLIGHT,))
    out[..., 3:] = u
    return out


def forward_dynamics(q, qd, u, params: RobotParams = PAPER_ROBOT) -> np.ndarray:
    """qf'' = Mf^-1 ((0, 0, 0, U2, U3) - Wf), shape (..., 5)."""
    M = mass_matrix(q, params)
    rhs = generalized_forces(u) - bias_forces(q, qd, params)
    M, rhs = np.broadcast_arrays(M, rhs[..., None])
    return np.linalg.solve(M, rhs)[..., 0]


def inverse_dynamics(q, qd, qdd, params: RobotParams = PAPER_ROBOT) -> np.ndarray:
    """Mf qf'' + Wf, shape (..., 5): the generalized forces the motion needs. A motion of the
    free body has its first three entries zero (no force on hook 1, no hook torque)."""
    qdd = dynamics.as_state("qdd", qdd, width=NQ_FLIGHT)
    return np.einsum("...ij,...j->...i", mass_matrix(q, params), qdd) + bias_forces(q, qd, params)


def centre_of_mass(q, params: RobotParams = PAPER_ROBOT) -> np.ndarray:
    """The whole robot's centre of mass (x, z) (m), p + S(theta) / M, shape (..., 2)."""
    q = dynamics.as_state("q", q, width=NQ_FLIGHT)
    K1, K2, K3 = mass_moments(params)
    p1, p2, p3 = _angles(q)
    sx = K1 * np.sin(p1) + K2 * np.sin(p2) + K3 * np.sin(p3)
    sz = -(K1 * np.cos(p1) + K2 * np.cos(p2) + K3 * np.cos(p3))
    return q[..., :2] + np.stack([sx, sz], axis=-1) / total_mass(params)


def kinetic_energy(q, qd, params: RobotParams = PAPER_ROBOT) -> np.ndarray:
    """T = 1/2 qf'^T Mf qf' (J), shape (...)."""
    qd = dynamics.as_state("qd", qd, width=NQ_FLIGHT)
    return 0.5 * np.einsum("...i,...ij,...j->...", qd, mass_matrix(q, params), qd)


def potential_energy(q, params: RobotParams = PAPER_ROBOT) -> np.ndarray:
    """V = M g z_com (J), shape (...), zero with the centre of mass at z = 0."""
    return total_mass(params) * params.g * centre_of_mass(q, params)[..., 1]


__all__ = [
    "NQ_FLIGHT",
    "bias_forces",
    "centre_of_mass",
    "coupling",
    "forward_dynamics",
    "generalized_forces",
    "inverse_dynamics",
    "kinetic_energy",
    "mass_matrix",
    "mass_moments",
    "potential_energy",
    "total_mass",
]
