"""Time-varying LQR along a planned swing: feedback on the whole state, passive link 1 included.

The PD of :mod:`brachiation_mj.control.tracking` corrects theta2 and theta3 only; an error in
the passive theta1 (the swing's energy) reaches the hand unchanged. Here the feedback acts on
the full state x = (theta1, theta2, theta3, theta1', theta2', theta3') (paper order):

    U(t_k) = U_plan(t_k) - K_k (x - x_plan(t_k)),           (U2, U3) in N m

saturated to the Table 3 envelope at the measured joint speed
(:func:`brachiation_mj.robot.motor.torque_limits`) and delivered by the same current drive as
:class:`~brachiation_mj.control.tracking.TrackingController`
(:func:`brachiation_mj.robot.motor.drive_voltage`).

**Linearization.** One MuJoCo step at DT of the model the controller assumes -- the nominal
robot as ideal torque sources (``mjcf.loader.load_model("torque")``), contacts off, as the
swing must not touch a bar -- is differentiated at every sample of the plan by centred
differences of ``mj_step``, giving x_{k+1} ~ A_k x_k + B_k u_k. (This is what
``mujoco.mjd_transitionFD`` computes, but MuJoCo 4's refuses the RK4 integrator the model and
the task use: "mjd_transitionFD: RK4 integrator is not supported"; linearizing a different
integrator would differ from the simulated step by O(DT^2).)

**Gains.** The discrete Riccati recursion backwards from T,

    P_N = Q_f,   K_k = (R + B_k^T P_{k+1} B_k)^-1 B_k^T P_{k+1} A_k,
    P_k = Q + A_k^T P_{k+1} (A_k - B_k K_k),

one gain per DT step; after T the last gain K_{N-1} is held (with the final posture at rest as
the reference) until the grasp.

**Why the first TVLQR failed, and the weights here.** The task only asks that hook2_tip reach
bar_target's axis within 5 mm, slower than 0.2 m/s. The project's first TVLQR (commit e7e4343
removed it) used Bryson scales (5 mrad on theta1, 10 mrad on theta2, theta3, 0.05-0.1 rad/s,
0.3 N m) for Q and R and Q_f = 10 Q, all in joint space. Two things went wrong (reproduced with
this class, ``terminal=10 * Q``): (1) the running cost is summed over the 323 steps of the
swing, so a terminal weight of 10 Q is worth 3 % of it: the gains regulate the joint path,
not the end; (2) a joint-space cost asks for all three angles, but link 1 is passive and
three angles place a 2-D hand -- one combination of the angles is free at T. From a start
1 deg off in theta1 it ended with theta1 -0.88 deg and theta3 -0.50 deg off, which add up at
the hand: 5.2 mm from the bar against the PD's 4.4 mm, and 83 of 100 realistic episodes
(seeds 0-99) against the PD's 91.

Here the terminal cost charges only what the grasp depends on, the hand's position and
velocity error mapped through the kinematics Jacobian J (4 x 6, eqs. 2-1 .. 2-8):

    Q_f = J^T W J + eps I,   W = diag(1/p^2, 1/p^2, 1/v^2, 1/v^2)

with p = :data:`HAND_POSITION_SCALE` (1 mm: a fifth of the capture radius),
v = :data:`HAND_SPEED_SCALE` (0.05 m/s: a quarter of the grasp speed limit) and
eps = :data:`TERMINAL_REGULARIZATION` (1 rad^-2) so that P_N is positive definite. The
running cost is light against it (the AcroMonk/RicMonk projects use Q ~ diag(1, 1, 10-17, 1,
2, 1), R 5-25, Q_f ~ I for robots with 10x larger torques and errors; here the running Q is
:data:`STATE_WEIGHTS` = 10 rad^-2 on angles, 0.1 (rad/s)^-2 on rates, R = :data:`TORQUE_WEIGHT`
= 1 N^-2 m^-2): summed over the swing it keeps the path near the plan without competing with
the terminal cost. From the same 1 deg start the hand ends 1.4 mm from the bar (theta2 and
theta3 each about 2.7 deg off, in the direction that leaves the hand in place).
Tuned on seeds 0-99 of ``studies.robustness`` with every realistic factor at 2x and 3x (at the
realistic level the first guess already grasped 100/100: no signal to tune on): at 2x / 3x the defaults
grasp 99 / 74 of 100; p = 2 mm 89 at 2x; v = 0.02 or 0.03 m/s 73 / 68 at 3x; R = 0.1 or 0.3:
38 at 2x / 46 at 3x (gains up to 255 N m/rad); R = 3 or 10: 73 at
3x / 86 at 2x; running Q 10x larger: 38 at 2x; 10x smaller: 93 at 2x.

**A terminal target off the plan's end** (``hand_target_offset_m``, default none). The plan
puts the tip on the bar's axis at rest; there the finger (a 4 mm capsule 14 mm from the tip)
is 14 mm from the axis, just short of the 14.5 mm at which it touches the 10 mm bar (touch
gap 0.5 mm): the catch region is the part of the 5 mm capture disc on the far side of the
axis from the finger. With a target offset y* = (dx, dz) the terminal cost becomes
(J e_N - (y*, 0))^T W (J e_N - (y*, 0)) + eps ``|e_N|^2``, i.e. e^T Q_f e - 2 s_N^T e with
s_N = J^T W (y*, 0), and the optimal control gains an affine term
(:func:`terminal_feedforward`):

    U(t_k) = U_plan(t_k) - K_k (x - x_plan(t_k)) + k_k,
    k_k = (R + B_k^T P_{k+1} B_k)^-1 B_k^T s_{k+1},   s_k = (A_k - B_k K_k)^T s_{k+1},

the same K and P; after T the feedback's reference is the terminal cost's minimum
e* = Q_f^-1 s_N (k_N = K_N e*). :func:`seat_offset` aims the tip :data:`SEAT_DEPTH` (2.5 mm,
the middle of the catch region along the finger's direction) from the axis away from the
finger: the bar seats into the hook's curl. The gait (``sim/swing_tracker.py``) tracks with it; the
swing studies keep the plain controller. Why: in the realistic ladder (``brachiation-mj
ladder --scenario realistic``) hand 1 (the mirrored swing) approaches from the finger's side and
stopped 1.6-2.7 mm short on that side: the tip inside the capture radius, the finger 15.7-18 mm
from the axis, no touch (8 of 100 episodes at seed 0, 14 of 100 at seed 1000). Tuned on seed
1000 only: depth 0 / 1.5 / 2.5 / 3.5 mm reach bar 21 in 86 / 99 / 100 / 98 of 100. From the
exact start (ideal torques) the tip ends 2.2 mm along the offset's direction (test).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import mujoco
import numpy as np

from brachiation_mj.errors import ParameterError
from brachiation_mj.mjcf import conventions, loader
from brachiation_mj.planning.overrides import with_overrides
from brachiation_mj.planning.trajectory import Trajectory
from brachiation_mj.robot import kinematics
from brachiation_mj.robot.hand_jacobian import hook2_jacobian
from brachiation_mj.robot.motor import drive_voltage, torque_limits
from brachiation_mj.robot.params import PAPER_MOTOR, MotorParams, RobotParams

#: Running state cost, diag over (theta1, theta2, theta3) in rad^-2 and their rates in
#: (rad/s)^-2.
STATE_WEIGHTS: tuple[float, ...] = (10.0, 10.0, 10.0, 0.1, 0.1, 0.1)
#: Running torque cost R (N^-2 m^-2), the same for U2 and U3.
TORQUE_WEIGHT: float = 1.0
#: Acceptable hand position error (m) in the terminal cost.
HAND_POSITION_SCALE: float = 0.001
#: Acceptable hand speed error (m/s) in the terminal cost.
HAND_SPEED_SCALE: float = 0.05
#: Joint-space regularization of the terminal cost (rad^-2, (rad/s)^-2).
TERMINAL_REGULARIZATION: float = 1.0
#: How far (m) :func:`seat_offset` aims the tip past the bar's axis, away from the finger.
SEAT_DEPTH: float = 0.0025


def _check_vector(name: str, value, size: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (size,) or not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise ParameterError(f"{name} must be {size} finite numbers >= 0, got {value!r}")
    return arr


def _positive(name: str, value) -> float:
    ok = isinstance(value, (int, float, np.floating)) and not isinstance(value, bool)
    if not ok or not np.isfinite(value) or value <= 0:
        raise ParameterError(f"{name} must be a finite number > 0, got {value!r}")
    return float(value)


def linearize(trajectory: Trajectory, eps: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """(A_k, B_k), shapes (N, 6, 6) and (N, 6, 2), of one MuJoCo step (the trajectory's DT) of
    the torque variant of the trajectory's robot, at each sample k < N; paper-order state."""
    t = trajectory.t
    dt = np.diff(t)
    if not np.allclose(dt, dt[0], rtol=1e-9, atol=1e-12):
        raise ParameterError("the trajectory must be sampled at a constant step to linearize it")
    model = loader.load_model("torque", trajectory.robot, trajectory.motor)
    model.opt.timestep = float(dt[0])
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    data = mujoco.MjData(model)
    n = t.size - 1
    A = np.empty((n, 6, 6))
    B = np.empty((n, 6, 2))
    mj = list(conventions.MJ_FROM_PAPER)

    def step(x, u, time):
        data.qpos[:] = x[:3][mj]
        data.qvel[:] = x[3:][mj]
        data.ctrl[:] = u
        data.time = time
        data.act[:] = 0.0
        mujoco.mj_step(model, data)
        return np.concatenate([conventions.to_paper(data.qpos), conventions.to_paper(data.qvel)])

    x_plan = np.concatenate([trajectory.q, trajectory.qd], axis=1)
    for k in range(n):
        x, u, tk = x_plan[k], trajectory.u[k], float(t[k])
        for i in range(6):
            d = np.zeros(6)
            d[i] = eps
            A[k, :, i] = (step(x + d, u, tk) - step(x - d, u, tk)) / (2 * eps)
        for i in range(2):
            d = np.zeros(2)
            d[i] = eps
            B[k, :, i] = (step(x, u + d, tk) - step(x, u - d, tk)) / (2 * eps)
    return A, B


def hand_jacobian(q, qd, robot: RobotParams, eps: float = 1e-7) -> np.ndarray:
    """d(hook2_tip position (x, z), velocity (x, z)) / d(theta, theta'), shape (4, 6).

    Position from :func:`kinematics.hook2` (eqs. 2-1 .. 2-8); velocity = J_p(q) theta'.
    Central differences (the map is smooth and cheap)."""
    q = np.asarray(q, dtype=float)
    qd = np.asarray(qd, dtype=float)

    def f(x):
        return np.concatenate([kinematics.hook2(x[:3], robot), hook2_jacobian(x[:3], robot, eps) @ x[3:]])

    x0 = np.concatenate([q, qd])
    J = np.empty((4, 6))
    h = 1e-5
    for i in range(6):
        d = np.zeros(6)
        d[i] = h
        J[:, i] = (f(x0 + d) - f(x0 - d)) / (2 * h)
    return J


def terminal_cost(
    trajectory: Trajectory,
    position_scale: float = HAND_POSITION_SCALE,
    speed_scale: float = HAND_SPEED_SCALE,
    regularization: float = TERMINAL_REGULARIZATION,
) -> np.ndarray:
    """Q_f = J^T W J + eps I (6 x 6) at the plan's final state (see the module docstring)."""
    p = _positive("position_scale", position_scale)
    v = _positive("speed_scale", speed_scale)
    reg = float(regularization)
    if not np.isfinite(reg) or reg < 0:
        raise ParameterError(f"regularization must be a finite number >= 0, got {regularization!r}")
    J = hand_jacobian(trajectory.q[-1], trajectory.qd[-1], trajectory.robot)
    W = np.diag([1 / p**2, 1 / p**2, 1 / v**2, 1 / v**2])
    return J.T @ W @ J + reg * np.eye(6)


def finger_direction(trajectory: Trajectory) -> np.ndarray:
    """Unit (x, z) from hook2_tip to the axis of its finger ``hook2`` at the plan's final
    posture, from the MJCF's hook (the model the plan is for; in a hand-1 view the mirrored
    robot's link 2 is the real link 1, whose hook is built the same about its link)."""
    model = loader.load_model("torque", trajectory.robot, trajectory.motor)
    data = mujoco.MjData(model)
    data.qpos[:] = conventions.to_mujoco(trajectory.q[-1])
    mujoco.mj_kinematics(model, data)
    v = data.geom_xpos[model.geom("hook2").id, ::2] - data.site_xpos[model.site("hook2_tip").id, ::2]
    return v / np.linalg.norm(v)


def seat_offset(trajectory: Trajectory, depth: float = SEAT_DEPTH) -> np.ndarray:
    """The tip's target at T relative to the plan's end (x, z in m): ``depth`` from the bar's
    axis away from the finger, i.e. the bar ``depth`` into the hook's curl."""
    depth = float(depth)
    if not np.isfinite(depth) or depth < 0:
        raise ParameterError(f"depth must be a finite number >= 0 (m), got {depth!r}")
    return -depth * finger_direction(trajectory)


def terminal_feedforward(
    A: np.ndarray, B: np.ndarray, R: np.ndarray, K: np.ndarray, P: np.ndarray, Qf: np.ndarray, s_terminal: np.ndarray
) -> np.ndarray:
    """The affine part of the LQR whose terminal cost is e^T Q_f e - 2 s_N^T e (a target
    away from the plan's end): k_k = (R + B_k^T P_{k+1} B_k)^-1 B_k^T s_{k+1},
    s_k = (A_k - B_k K_k)^T s_{k+1}; shape (N + 1, 2). After T (k = N) the feedback's
    reference is the terminal cost's minimum e* = Q_f^-1 s_N: k_N = K_N e*."""
    n = A.shape[0]
    ff = np.zeros((n + 1, B.shape[2]))
    s = np.asarray(s_terminal, dtype=float)
    ff[n] = K[n] @ np.linalg.solve(Qf, s)
    for k in range(n - 1, -1, -1):
        a, b, p = A[k], B[k], P[k + 1]
        ff[k] = np.linalg.solve(R + b.T @ p @ b, b.T @ s)
        s = (a - b @ K[k]).T @ s
    return ff


def riccati(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, Qf: np.ndarray):
    """Gains K (N + 1, 2, 6) and cost-to-go P (N + 1, 6, 6) of the backward recursion;
    K[N] = K[N-1] (held after T)."""
    n = A.shape[0]
    K = np.empty((n + 1, B.shape[2], A.shape[1]))
    P = np.empty((n + 1, A.shape[1], A.shape[1]))
    P[n] = Qf
    for k in range(n - 1, -1, -1):
        a, b, p = A[k], B[k], P[k + 1]
        bp = b.T @ p
        K[k] = np.linalg.solve(R + bp @ b, bp @ a)
        pk = Q + a.T @ p @ (a - b @ K[k])
        P[k] = 0.5 * (pk + pk.T)
    K[n] = K[n - 1]
    return K, P


@dataclasses.dataclass(frozen=True)
class TVLQRWeights:
    """The costs of :class:`TVLQRController`: the running state weights (6, the diagonal of Q
    on (q, qd) errors), the torque weight (R = weight * I), and the hand-space terminal cost's
    scales (:func:`terminal_cost`: hand position in m, hand speed in m/s, the regularization
    of the joint-space rest). Checked by the controller."""

    state_weights: tuple[float, ...] = STATE_WEIGHTS
    torque_weight: float = TORQUE_WEIGHT
    hand_position_scale: float = HAND_POSITION_SCALE
    hand_speed_scale: float = HAND_SPEED_SCALE
    terminal_regularization: float = TERMINAL_REGULARIZATION


class TVLQRController:
    """Planned torque minus K(t) times the full-state error, saturated, as dcmotor voltages.

    Same interface as :class:`~brachiation_mj.control.tracking.TrackingController`:
    ``reset()``, ``planned(t)``, ``torque(t, q, qd)``, ``voltage(t, q, qd)`` (paper order).
    ``weights`` (:class:`TVLQRWeights`, default its defaults) with the fields ``overrides``
    names replaced (``TVLQRController(traj, torque_weight=2.0)``). ``linearization=(A, B)``
    reuses one from :func:`linearize` (it depends on the plan only); ``terminal`` replaces the
    hand-space terminal cost by a given 6 x 6 Q_f (for comparisons, e.g. the joint-space one
    the project first tried). ``hand_target_offset_m`` (x, z in m)
    moves the terminal cost's hand target off the plan's end (e.g. :func:`seat_offset`); its
    feed-forward is ``ff`` (N + 1, 2) in N m, zero without one.
    """

    def __init__(
        self,
        trajectory: Trajectory,
        motor: MotorParams = PAPER_MOTOR,
        weights: TVLQRWeights | None = None,
        linearization: tuple[np.ndarray, np.ndarray] | None = None,
        terminal: np.ndarray | None = None,
        hand_target_offset_m=(0.0, 0.0),
        **overrides: Any,
    ) -> None:
        if not isinstance(trajectory, Trajectory):
            raise ParameterError(f"trajectory must be a Trajectory, got {type(trajectory).__name__}")
        if not isinstance(motor, MotorParams):
            raise ParameterError(f"motor must be a MotorParams, got {type(motor).__name__}")
        w = with_overrides(TVLQRWeights, weights, overrides)
        self.weights = w
        self.trajectory = trajectory
        self.motor = motor
        self.Q = np.diag(_check_vector("state_weights", w.state_weights, 6))
        self.R = _positive("torque_weight", w.torque_weight) * np.eye(2)
        if terminal is None:
            self.Qf = terminal_cost(trajectory, w.hand_position_scale, w.hand_speed_scale, w.terminal_regularization)
        else:
            self.Qf = np.asarray(terminal, dtype=float)
            if (
                self.Qf.shape != (6, 6)
                or not np.all(np.isfinite(self.Qf))
                or not np.allclose(self.Qf, self.Qf.T)
                or np.linalg.eigvalsh(self.Qf).min() < 0
            ):
                raise ParameterError(
                    f"terminal must be a symmetric positive semi-definite 6 x 6 matrix, got {terminal!r}"
                )
        if linearization is None:
            linearization = linearize(trajectory)
        A, B = (np.asarray(m, dtype=float) for m in linearization)
        n = trajectory.t.size - 1
        if A.shape != (n, 6, 6) or B.shape != (n, 6, 2):
            raise ParameterError(
                f"linearization must have shapes ({n}, 6, 6) and ({n}, 6, 2), got {A.shape} and {B.shape}"
            )
        self.A, self.B = A, B
        self.K, self.P = riccati(A, B, self.Q, self.R, self.Qf)
        offset = np.asarray(hand_target_offset_m, dtype=float)
        if offset.shape != (2,) or not np.all(np.isfinite(offset)):
            raise ParameterError(
                f"hand_target_offset_m must be two finite numbers (x, z) in m, got {hand_target_offset_m!r}"
            )
        self.hand_target_offset_m = offset
        self.ff = np.zeros((n + 1, 2))
        if np.any(offset != 0.0):
            if terminal is not None:
                raise ParameterError("hand_target_offset_m needs the hand-space terminal cost, not a given terminal")
            J = hand_jacobian(trajectory.q[-1], trajectory.qd[-1], trajectory.robot)
            W = np.diag(
                [
                    1 / w.hand_position_scale**2,
                    1 / w.hand_position_scale**2,
                    1 / w.hand_speed_scale**2,
                    1 / w.hand_speed_scale**2,
                ]
            )
            s_n = J.T @ W @ np.array([offset[0], offset[1], 0.0, 0.0])
            self.ff = terminal_feedforward(A, B, self.R, self.K, self.P, self.Qf, s_n)
        self._t = trajectory.t
        self._x = np.concatenate([trajectory.q, trajectory.qd], axis=1)
        self._u = trajectory.u
        self._dt = float(self._t[1] - self._t[0])
        self.reset()

    @property
    def samples(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The plan as :meth:`planned` interpolates it: times t (N + 1,) in s, states
        x = (q, qd) (N + 1, 6) in rad and rad/s, torques u (N + 1, 2) in N m."""
        return self._t, self._x, self._u

    @property
    def gain_step_s(self) -> float:
        """The gain schedule's step (s): :meth:`gain` holds K of sample floor(t / step) until T."""
        return self._dt

    def reset(self) -> None:
        """Forget any state (this controller keeps none; kept for the interface)."""

    def _index(self, t: float) -> int:
        """The gain step of time ``t`` (s): the sample at or before t, N after T."""
        n = self._t.size - 1
        if t >= self._t[-1] - 1e-9:
            return n
        return max(0, min(n, int(np.floor(t / self._dt + 1e-6))))

    def gain(self, t: float) -> np.ndarray:
        """K(t), shape (2, 6): N m/rad and N m s/rad."""
        return self.K[self._index(t)]

    def planned(self, t: float):
        """(q, qd, u) planned at ``t`` (s), linear between samples; after T the final posture
        at rest with the last planned torque (as TrackingController)."""
        tr = self._t
        if t >= tr[-1]:
            return self._x[-1, :3].copy(), np.zeros(3), self._u[-1].copy()
        if t <= 0.0:
            return self._x[0, :3].copy(), self._x[0, 3:].copy(), self._u[0].copy()
        i = int(np.searchsorted(tr, t, side="right") - 1)
        w = (t - tr[i]) / (tr[i + 1] - tr[i])
        x = (1.0 - w) * self._x[i] + w * self._x[i + 1]
        u = (1.0 - w) * self._u[i] + w * self._u[i + 1]
        return x[:3], x[3:], u

    def feedback(self, t: float, q, qd) -> np.ndarray:
        """-K(t) (x - x_plan(t)) + k(t) in N m, unsaturated (k: the terminal target's
        feed-forward, zero without ``hand_target_offset_m``)."""
        q_p, qd_p, _ = self.planned(t)
        err = np.concatenate([np.asarray(q, dtype=float) - q_p, np.asarray(qd, dtype=float) - qd_p])
        # -K e summed term by term, left to right (not a BLAS dot, whose order and fused
        # multiply-adds vary): the gait's per-step float path (sim/swing_tracker.py) sums the same way,
        # so both give the same bits
        k = -self.gain(t)
        fb = k[:, 0] * err[0]
        for j in range(1, 6):
            fb = fb + k[:, j] * err[j]
        return fb + self.ff[self._index(t)]

    def torque(self, t: float, q, qd) -> np.ndarray:
        """(U2, U3) in N m: planned torque plus the feedback, inside the envelope at qd."""
        _, _, u_p = self.planned(t)
        u = u_p + self.feedback(t, q, qd)
        lower, upper = torque_limits(np.asarray(qd, dtype=float)[1:], self.motor)
        return np.clip(u, lower, upper)

    def voltage(self, t: float, q, qd) -> np.ndarray:
        """Armature voltages (V) for the motors in ctrl order (U2's, U3's)."""
        qd = np.asarray(qd, dtype=float)
        return drive_voltage(self.torque(t, q, qd), qd[1:], self.motor)


__all__ = [
    "HAND_POSITION_SCALE",
    "HAND_SPEED_SCALE",
    "SEAT_DEPTH",
    "STATE_WEIGHTS",
    "TERMINAL_REGULARIZATION",
    "TORQUE_WEIGHT",
    "TVLQRController",
    "TVLQRWeights",
    "finger_direction",
    "hand_jacobian",
    "linearize",
    "riccati",
    "seat_offset",
    "terminal_cost",
    "terminal_feedforward",
]
