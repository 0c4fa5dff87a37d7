"""Steps 4 and 5 of the paper's section 3: link 1 (passive) by classic RK4 at DT from eq. 3-1,
U2, U3 by eqs. 3-2/3-3, scores E1, E2 (eqs. 3-4, 3-5), for a batch of via-point sets at once.

Eq. 3-1 is :func:`brachiation_mj.robot.dynamics.theta1_acceleration_terms` (theta1'' affine in
theta1', sin theta1 and cos theta1 once links 2 and 3 follow their profiles) and eqs. 3-2/3-3
:func:`~brachiation_mj.robot.dynamics.shoulder_torques_from_terms`: the constants of eq. 2-9
are :func:`~brachiation_mj.robot.dynamics.lumped_constants`, stated once. The time-only terms
of a block of :data:`_BLOCK_STEPS` RK4 steps are computed once for the whole batch.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from brachiation_mj.checks import check_choice, check_int
from brachiation_mj.errors import StateError
from brachiation_mj.planning import metrics
from brachiation_mj.planning.metrics import Weights, default_weights
from brachiation_mj.planning.overrides import with_overrides
from brachiation_mj.planning.paper_method.profiles import (
    SPLINE_BCS,
    THETA2_PROFILES,
    theta2T,
    theta3_basis,
    via_batch,
    via_times,
)
from brachiation_mj.planning.trajectory import Trajectory
from brachiation_mj.robot import dynamics
from brachiation_mj.robot.params import (
    DT,
    FINAL_POSTURE,
    INITIAL_POSTURE,
    PAPER_MOTOR,
    PAPER_ROBOT,
    SWING_TIME,
    MotorParams,
    RobotParams,
    swing_steps,
)


@dataclass(frozen=True)
class _Grid:
    """Everything that depends on the time grid only (not on the candidates)."""

    n: int
    t: np.ndarray  # (N+1,)
    B: tuple[np.ndarray, np.ndarray, np.ndarray]  # each (2N+1, K+2), half-step grid
    th2: tuple[np.ndarray, np.ndarray, np.ndarray]  # each (2N+1,)
    time_terms: tuple[np.ndarray, ...]  # cos th2, sin th2, th2', th2'' (2N+1,)


_GRID_CACHE: dict[tuple, _Grid] = {}


def _grid(T: float, K: int, bc: str, profile: str, dt: float, robot: RobotParams) -> _Grid:
    key = (float(T), K, bc, profile, float(dt), robot)
    g = _GRID_CACHE.get(key)
    if g is None:
        n = swing_steps(T, dt)
        # RK4 stage times t_k, t_k + dt/2, t_k + dt: the half-step grid (t_k = k T / N = k dt).
        th = np.linspace(0.0, float(T), 2 * n + 1)
        th2 = theta2T(th, T, profile)
        g = _Grid(n, th[::2].copy(), theta3_basis(th, T, K, bc), th2, (np.cos(th2[0]), np.sin(th2[0]), th2[1], th2[2]))
        if len(_GRID_CACHE) > 32:
            _GRID_CACHE.clear()
        _GRID_CACHE[key] = g
    return g


@dataclass
class RolloutResult:
    """Scores of a batch of candidates, shape (n,); arrays (N+1, n) if asked for."""

    E1: np.ndarray
    E2: np.ndarray
    objective: np.ndarray  # E1 + E2
    theta1_end_rad: np.ndarray
    theta1_velocity_end_rad_s: np.ndarray
    theta3_velocity_end_rad_s: np.ndarray
    u_peak_nm: np.ndarray  # (n, 2): max |U2|, max |U3|
    arrays: dict[str, np.ndarray] | None = None  # t, q, qd, qdd (N+1, n, 3), u (N+1, n, 2)

    def to_dict(self) -> dict[str, Any]:
        """The scores and end values as lists (JSON-ready; the arrays are left out)."""
        return {
            "E1": self.E1.tolist(),
            "E2": self.E2.tolist(),
            "objective": self.objective.tolist(),
            "theta1_end_rad": self.theta1_end_rad.tolist(),
            "theta1_velocity_end_rad_s": self.theta1_velocity_end_rad_s.tolist(),
            "theta3_velocity_end_rad_s": self.theta3_velocity_end_rad_s.tolist(),
            "u_peak_nm": self.u_peak_nm.tolist(),
        }


def _block_terms(g: _Grid, knotsT: np.ndarray, rows: slice, robot: RobotParams) -> dynamics.Eq31Terms:
    """Eq. 3-1's terms on half-step rows ``rows`` for the candidates' knot values ``knotsT``."""
    th3, w3, a3 = (b[rows] @ knotsT for b in g.B)
    c2, s2, w2, a2 = (x[rows, None] for x in g.time_terms)
    return dynamics.theta1_acceleration_terms((c2, s2), (np.cos(th3), np.sin(th3)), (w2, w3), (a2, a3), robot)


_BLOCK_STEPS = 10


def _rollout_chunk(v: np.ndarray, g: _Grid, robot: RobotParams, dt: float, q0: tuple, qf: tuple, want_arrays: bool):
    """RK4 of eq. 3-1 for via points ``v`` (nb, K); torques and states on the DT grid."""
    n = g.n
    nb = v.shape[0]
    knotsT = np.empty((v.shape[1] + 2, nb))
    knotsT[0] = q0[2]
    knotsT[1:-1] = v.T
    knotsT[-1] = qf[2]
    th1 = np.empty((n + 1, nb))
    w1 = np.empty((n + 1, nb))
    acc1 = np.empty((n + 1, nb))
    u2 = np.empty((n + 1, nb))
    u3 = np.empty((n + 1, nb))
    s1 = np.empty((n + 1, nb))  # sin theta1, cos theta1 at the samples (from RK4 stage 1)
    c1 = np.empty((n + 1, nb))
    x = np.full(nb, q0[0])
    w = np.zeros(nb)
    h = dt
    hh = 0.5 * dt
    h6 = dt / 6.0
    sin = np.sin
    cos = np.cos
    for k0 in range(0, n, _BLOCK_STEPS):
        k1 = min(k0 + _BLOCK_STEPS, n)
        last = k1 == n
        terms = _block_terms(g, knotsT, slice(2 * k0, 2 * k1 + 1), robot)
        al, be, ga, de = terms.al, terms.be, terms.ga, terms.de
        for k in range(k0, k1):
            r = 2 * (k - k0)
            th1[k] = x
            w1[k] = w
            sx = sin(x, out=s1[k])
            cx = cos(x, out=c1[k])
            k1v = al[r] * w + be[r] + ga[r] * sx + de[r] * cx
            acc1[k] = k1v
            xa = x + hh * w
            wa = w + hh * k1v
            k2v = al[r + 1] * wa + be[r + 1] + ga[r + 1] * sin(xa) + de[r + 1] * cos(xa)
            xb = x + hh * wa
            wb = w + hh * k2v
            k3v = al[r + 1] * wb + be[r + 1] + ga[r + 1] * sin(xb) + de[r + 1] * cos(xb)
            xc = x + h * wb
            wc = w + h * k3v
            k4v = al[r + 2] * wc + be[r + 2] + ga[r + 2] * sin(xc) + de[r + 2] * cos(xc)
            x = x + h6 * (w + 2.0 * (wa + wb) + wc)
            w = w + h6 * (k1v + 2.0 * (k2v + k3v) + k4v)
        if last:
            r = 2 * (n - k0)
            th1[n] = x
            w1[n] = w
            sx = sin(x, out=s1[n])
            cx = cos(x, out=c1[n])
            acc1[n] = al[r] * w + be[r] + ga[r] * sx + de[r] * cx
        # Eqs. 3-2/3-3 at the block's grid samples (even rows).
        k_end = k1 + 1 if last else k1
        even = dynamics.Eq31Terms(*(term[0 : 2 * (k_end - k0) : 2] for term in terms))
        u2[k0:k_end], u3[k0:k_end] = dynamics.shoulder_torques_from_terms(
            even, s1[k0:k_end], c1[k0:k_end], w1[k0:k_end], acc1[k0:k_end], robot
        )
    w3_end = g.B[1][2 * n] @ knotsT
    arrays = None
    if want_arrays:
        shape = (n + 1, nb)
        th3, w3, a3 = (b[::2] @ knotsT for b in g.B)
        th2, w2, a2 = (np.broadcast_to(x[::2, None], shape) for x in g.th2)
        arrays = {
            "t": g.t,
            "q": np.stack([th1, th2, th3], axis=-1),
            "qd": np.stack([w1, w2, w3], axis=-1),
            "qdd": np.stack([acc1, a2, a3], axis=-1),
            "u": np.stack([u2, u3], axis=-1),
        }
    return u2, u3, th1[n], w1[n], w3_end, arrays


@dataclass(frozen=True)
class RolloutOptions:
    """How :func:`rollout` turns via points into a swing: ``theta2_profile`` and ``bc`` (the
    spline's end condition) of the profiles, ``weights`` of E1 and E2 (None:
    :func:`~brachiation_mj.planning.metrics.default_weights`), the robot and motor,
    ``chunk_size`` candidates per vectorized batch, the step ``dt`` (s), and the ``initial``
    and ``final`` postures (rad)."""

    theta2_profile: str = "quintic"
    bc: str = "natural"
    weights: Weights | None = None
    robot: RobotParams = PAPER_ROBOT
    motor: MotorParams = PAPER_MOTOR
    chunk_size: int = 2048
    dt: float = DT
    initial: tuple[float, float, float] = INITIAL_POSTURE
    final: tuple[float, float, float] = FINAL_POSTURE


def rollout(
    via_points,
    T: float = SWING_TIME,
    options: RolloutOptions | None = None,
    *,
    return_arrays: bool = False,
    **overrides: Any,
) -> RolloutResult:
    """Steps 3-5 for a batch of via-point sets (n, K) (or one set (K,)), vectorized.

    ``options`` a :class:`RolloutOptions`, ``overrides`` its field names. Returns E1, E2 and
    the objective E1 + E2 of each candidate; with ``return_arrays`` the sampled q, qd, qdd
    (N+1, n, 3) and u = (U2, U3) (N+1, n, 2) on the DT grid.
    """
    o = with_overrides(RolloutOptions, options, overrides)
    theta2_profile, bc, weights, robot, motor = o.theta2_profile, o.bc, o.weights, o.robot, o.motor
    chunk_size, dt, initial, final = o.chunk_size, o.dt, o.initial, o.final
    v = via_batch(via_points)
    K = v.shape[1]
    check_choice("theta2 profile", theta2_profile, THETA2_PROFILES)
    check_choice("spline end condition", bc, SPLINE_BCS)
    chunk_size = check_int("chunk_size", chunk_size, low=1)
    q0 = tuple(float(x) for x in dynamics.as_state("initial posture", initial))
    qf = tuple(float(x) for x in dynamics.as_state("final posture", final))
    g = _grid(T, K, bc, theta2_profile, dt, robot)
    w = weights if weights is not None else default_weights(T, robot, motor, dt)
    parts = []
    for start in range(0, v.shape[0], chunk_size):
        parts.append(_rollout_chunk(v[start : start + chunk_size], g, robot, dt, q0, qf, return_arrays))
    u2 = np.concatenate([p[0] for p in parts], axis=1)
    u3 = np.concatenate([p[1] for p in parts], axis=1)
    th1e = np.concatenate([p[2] for p in parts])
    w1e = np.concatenate([p[3] for p in parts])
    w3e = np.concatenate([p[4] for p in parts])
    e1, e2 = metrics.scores(u2, u3, th1e, w3e, w, qf[0])
    arrays = None
    if return_arrays:
        arrays = {"t": g.t}
        for name in ("q", "qd", "qdd", "u"):
            arrays[name] = np.concatenate([p[5][name] for p in parts], axis=1)
    peaks = np.stack([np.max(np.abs(u2), axis=0), np.max(np.abs(u3), axis=0)], axis=-1)
    return RolloutResult(e1, e2, e1 + e2, th1e, w1e, w3e, peaks, arrays)


def build_trajectory(
    via_points,
    T: float = SWING_TIME,
    *,
    theta2_profile: str = "quintic",
    bc: str = "natural",
    robot: RobotParams = PAPER_ROBOT,
    motor: MotorParams = PAPER_MOTOR,
    dt: float = DT,
    info: dict[str, Any] | None = None,
) -> Trajectory:
    """The Trajectory of one candidate (step 6 of the paper: its angles, rates, torques).

    theta1 from the RK4 rollout; theta1'' from eq. 3-1 and u = (U2, U3) from eq. 2-9 by
    :mod:`brachiation_mj.robot.dynamics`, so u == inverse_dynamics(q, qd, qdd)[..., 1:] and the
    passive row A1. qdd + W1 vanishes at every sample.
    """
    v = via_batch(via_points)
    if v.shape[0] != 1:
        raise StateError(f"build_trajectory takes one via-point set (K,), got shape {v.shape}")
    r = rollout(
        v, T, RolloutOptions(theta2_profile=theta2_profile, bc=bc, robot=robot, motor=motor, dt=dt), return_arrays=True
    )
    arrays = r.arrays
    assert arrays is not None  # return_arrays=True
    q = arrays["q"][:, 0]
    qd = arrays["qd"][:, 0]
    qdd = arrays["qdd"][:, 0].copy()
    qdd[:, 0] = dynamics.theta1_acceleration(q, qd, qdd[:, 1], qdd[:, 2], robot)
    u = dynamics.inverse_dynamics(q, qd, qdd, robot)[:, 1:]
    meta = {
        "theta2_profile": theta2_profile,
        "spline_bc": bc,
        "via_times_s": via_times(T, v.shape[1]).tolist(),
        "via_points_rad": v[0].tolist(),
    }
    meta.update(info or {})
    at_rest = bool(np.max(np.abs(qd[-1])) < 1e-6 and abs(q[-1, 0] - FINAL_POSTURE[0]) < 1e-6)
    status = (
        "paper method: ends at rest in the final posture"
        if at_rest
        else ("paper method: link 1 is passive; the swing does not end exactly in the final posture at rest (see info)")
    )
    return Trajectory(arrays["t"], q, qd, qdd, u, method="paper", robot=robot, motor=motor, status=status, info=meta)


__all__ = ["RolloutOptions", "RolloutResult", "build_trajectory", "rollout"]
