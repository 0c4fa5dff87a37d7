"""Eq. 2-9 on CasADi symbols: the statements of :mod:`brachiation_mj.robot.dynamics`
evaluated with CasADi's sin/cos (no second copy of the equations)."""

from __future__ import annotations

import casadi as ca

from brachiation_mj.robot import dynamics
from brachiation_mj.robot.params import PAPER_ROBOT, RobotParams


def _a_entries(t2, t3, p: RobotParams):
    """(A11, A12, A13, A22, A33) of eq. 2-9 on CasADi rows (dynamics' statement, CasADi's cos)."""
    return dynamics.mass_matrix_entries(t2, t3, p, cos=ca.cos)


def _w_entries(t1, t2, t3, w1, w2, w3, p: RobotParams):
    """(W1, W2, W3) of eq. 2-9 on CasADi rows (dynamics' statement, CasADi's sin)."""
    return dynamics.bias_force_entries(t1, t2, t3, w1, w2, w3, p, sin=ca.sin)


def mass_matrix_sx(q, params: RobotParams = PAPER_ROBOT) -> ca.SX:
    """A(theta) of eq. 2-9 as a 3x3 CasADi expression of the 3-vector ``q`` (paper order)."""
    a11, a12, a13, a22, a33 = _a_entries(q[1], q[2], params)
    return ca.vertcat(ca.horzcat(a11, a12, a13), ca.horzcat(a12, a22, a22), ca.horzcat(a13, a22, a33))


def bias_forces_sx(q, qd, params: RobotParams = PAPER_ROBOT) -> ca.SX:
    """W(theta, theta') of eq. 2-9 as a CasADi 3-vector expression (paper order)."""
    return ca.vertcat(*_w_entries(q[0], q[1], q[2], qd[0], qd[1], qd[2], params))


def inverse_dynamics_rows(Q, V, Acc, p: RobotParams):
    """(U1, U2, U3) rows (1 x M) of A theta'' + W for 3 x M matrices of points."""
    t1, t2, t3 = Q[0, :], Q[1, :], Q[2, :]
    a11, a12, a13, a22, a33 = _a_entries(t2, t3, p)
    w_1, w_2, w_3 = _w_entries(t1, t2, t3, V[0, :], V[1, :], V[2, :], p)
    d1, d2, d3 = Acc[0, :], Acc[1, :], Acc[2, :]
    u1 = a11 * d1 + a12 * d2 + a13 * d3 + w_1
    u2 = a12 * d1 + a22 * d2 + a22 * d3 + w_2
    u3 = a13 * d1 + a22 * d2 + a33 * d3 + w_3
    return u1, u2, u3


__all__ = ["bias_forces_sx", "inverse_dynamics_rows", "mass_matrix_sx"]
