"""Planar forward kinematics of eqs. 2-1 .. 2-8: where the hooks, shoulder and COMs are.

Points are (x, z) in metres in the plane of motion, x forward and z up, with hook 1 (the
pivot bar's axis) at the origin. Paper order (theta1, theta2, theta3); any batch shape.
"""

from __future__ import annotations

import numpy as np

from brachiation_mj.robot.dynamics import as_state
from brachiation_mj.robot.params import PAPER_ROBOT, RobotParams


def shoulder_xz(t1, params: RobotParams = PAPER_ROBOT, sin=np.sin, cos=np.cos):
    """Shoulder axis (x, z) (m) from theta1 (eqs. 2-1, 2-2), elementwise; ``sin``/``cos``
    numpy's or CasADi's (the one statement, used by the collocation constraints too)."""
    return params.l1 * sin(t1), -params.l1 * cos(t1)


def hook2_xz(t1, t2, t3, params: RobotParams = PAPER_ROBOT, sin=np.sin, cos=np.cos):
    """Hook 2's tip (x, z) (m): shoulder + l2 along phi2 = th1 + th2 + th3, elementwise.

    (phi2 is formed once per coordinate: on CasADi symbols the expression graph, and so the
    rounding of its derivatives, is then the one the collocation problem was tuned with.)"""
    return (params.l1 * sin(t1) + params.l2 * sin(t1 + t2 + t3), -params.l1 * cos(t1) - params.l2 * cos(t1 + t2 + t3))


def hook2_velocity_xz(q, qd, params: RobotParams = PAPER_ROBOT, sin=np.sin, cos=np.cos):
    """Hook 2's tip velocity (vx, vz) (m/s) from the angles ``q`` = (th1, th2, th3) and their
    rates ``qd`` = (w1, w2, w3), elementwise (each a number, an array or a CasADi expression)."""
    t1, t2, t3 = q
    w1, w2, w3 = qd
    phi2 = t1 + t2 + t3
    wphi = w1 + w2 + w3
    return (
        params.l1 * w1 * cos(t1) + params.l2 * wphi * cos(phi2),
        params.l1 * w1 * sin(t1) + params.l2 * wphi * sin(phi2),
    )


def hook2_speed2(t1, t2, t3, w1, w2, w3, params: RobotParams = PAPER_ROBOT, cos=np.cos):
    """Hook 2's tip speed squared (m^2/s^2), ``|v|^2`` of :func:`hook2_velocity_xz` in closed form:
    (l1 w1)^2 + (l2 wphi)^2 + 2 l1 l2 w1 wphi cos(phi2 - th1), wphi = w1 + w2 + w3."""
    l1, l2 = params.l1, params.l2
    phi2 = t1 + t2 + t3
    wphi = w1 + w2 + w3
    return (l1 * w1) ** 2 + (l2 * wphi) ** 2 + 2.0 * l1 * l2 * w1 * wphi * cos(phi2 - t1)


def _dir(angle: np.ndarray) -> np.ndarray:
    """Unit vector of a link hanging at ``angle`` from the downward vertical."""
    return np.stack([np.sin(angle), -np.cos(angle)], axis=-1)


def link_angles(q) -> np.ndarray:
    """Absolute angles (link 1, link 2, link 3) from the downward vertical: (th1, phi2, phi3)."""
    q = as_state("q", q)
    return np.stack([q[..., 0], q[..., 0] + q[..., 1] + q[..., 2], q[..., 0] + q[..., 2]], axis=-1)


def shoulder(q, params: RobotParams = PAPER_ROBOT) -> np.ndarray:
    """Shoulder axis (eqs. 2-1, 2-2), shape (..., 2)."""
    return params.l1 * _dir(link_angles(q)[..., 0])


def hook2(q, params: RobotParams = PAPER_ROBOT) -> np.ndarray:
    """Tip of link 2 (the reaching hand), shape (..., 2)."""
    phi = link_angles(q)
    return params.l1 * _dir(phi[..., 0]) + params.l2 * _dir(phi[..., 1])


def hook2_jacobian(q, params: RobotParams = PAPER_ROBOT, eps: float = 1e-7) -> np.ndarray:
    """d hook2 (x, z) / d theta at one posture ``q`` (3,), shape (2, 3): central differences of
    :func:`hook2` with the step ``eps`` (rad); ``hook2_jacobian(q) @ qd`` is the hand's velocity."""
    cols = []
    for i in range(3):
        d = np.zeros(3)
        d[i] = eps
        cols.append((hook2(q + d, params) - hook2(q - d, params)) / (2 * eps))
    return np.stack(cols, axis=-1)


def torso_tip(q, params: RobotParams = PAPER_ROBOT) -> np.ndarray:
    """Far end of link 3 (the body), shape (..., 2)."""
    phi = link_angles(q)
    return params.l1 * _dir(phi[..., 0]) + params.l3 * _dir(phi[..., 2])


def centres_of_mass(q, params: RobotParams = PAPER_ROBOT) -> np.ndarray:
    """COMs of (joint lump, link 1, link 2, link 3) (eqs. 2-1 .. 2-8), shape (..., 4, 2)."""
    phi = link_angles(q)
    p = params
    s = p.l1 * _dir(phi[..., 0])
    return np.stack(
        [s, p.a1 * _dir(phi[..., 0]), s + p.a2 * _dir(phi[..., 1]), s + p.a3 * _dir(phi[..., 2])],
        axis=-2,
    )


def link_points(q, params: RobotParams = PAPER_ROBOT) -> dict[str, np.ndarray]:
    """Named points for drawing: hook1, shoulder, hook2, torso_tip; each (..., 2)."""
    q = as_state("q", q)
    return {
        "hook1": np.zeros(q.shape[:-1] + (2,)),
        "shoulder": shoulder(q, params),
        "hook2": hook2(q, params),
        "torso_tip": torso_tip(q, params),
    }
