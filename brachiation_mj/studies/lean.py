"""The lean episode loop of the robustness study: the reference episode without its per-step layers.

The reference episode (:func:`brachiation_mj.studies.robustness.run_episode`) is dm_control's
loop, ``time_step = env.step(policy(time_step))`` with the policy a
:class:`~brachiation_mj.sim.sensing.SensedPolicy`: each control step builds the task's
observation and reward (which the outcome does not depend on) and runs the encoder, the
controller and the delay line as numpy operations on arrays of two or three numbers (about a
microsecond each, a few dozen per step: most of an episode's time, MuJoCo's step being 20-27 us).

:func:`run` plays the same episode after the environment's own reset (``env.reset()``: the
scenario's draw, the start, the hand opened); every control step is

1. :class:`LeanPolicy`: the encoder (quantization, plan-relative filtered velocity), the
   controller's ``planned``/``torque``/``voltage`` and the delay line of the
   :class:`SensedPolicy` it is built from, in Python floats: the same IEEE-754 operations in
   the same order on the same numbers (numpy's elementwise arithmetic rounds as Python's;
   ``np.rint`` as ``round``, signed zeros kept), hence the same results, bit for bit. The
   TVLQR's K(t) (x - x_plan) stays numpy's matrix-vector product on a fresh (2, 6) array, the
   call the controller makes (a sum in Python floats differs in the last bit: OpenBLAS sums in
   another order).
2. the physics' step as ``physics.step`` makes it (the supply fractions times the supply
   voltage into ``ctrl``, dm_control's legacy RK4 step: mj_step, mj_step1), the task's own
   rules (``task.after_step``: release, contacts, grasp, time limit) and dm_control's end of
   an episode (the task's termination or the step limit). A MuJoCo warning (a diverging
   step, which ``physics.step`` undoes from a copy of the state this loop does not take)
   hands the episode back to the reference loop.

So each episode's status, times and speeds equal the reference's exactly (tested on a sample;
1,000 realistic episodes per controller checked once: README, "Surviving a real robot").
Controllers other than the two of :mod:`brachiation_mj.control` (exact types) have no lean
form: :func:`lean_policy` returns None and the caller runs the reference loop.

Why not the batched lockstep engine (all episodes of a chunk stepped together through
``mujoco.rollout``, one ``MjModel`` per episode): MuJoCo's step (mj_step + mj_step1) is more
than half of a lean step already, rollout would still need an mj_step1 per episode and step for
the contacts the task reads, and a vectorized K(t) (x - x_plan) would not be the per-episode
product the reference computes (measured figures: README, "Surviving a real robot").
"""

from __future__ import annotations

import collections
import math
from bisect import bisect_right
from typing import Protocol

import mujoco
import numpy as np

from brachiation_mj.control.tracking import TrackingController
from brachiation_mj.control.tvlqr import TVLQRController
from brachiation_mj.mjcf.conventions import JOINTS
from brachiation_mj.planning.trajectory import Trajectory
from brachiation_mj.sim.sensing import SensedPolicy
from brachiation_mj.suite.physics import check_action


class _Plan:
    """``controller.planned(t)`` in floats: (q, qd) as 6 floats and u as 2 (the same lerp)."""

    def __init__(self, trajectory: Trajectory) -> None:
        self.t = trajectory.t.tolist()
        self.x = np.concatenate([trajectory.q, trajectory.qd], axis=1).tolist()
        self.u = trajectory.u.tolist()
        self.t_end = self.t[-1]
        self.end = (trajectory.q[-1].tolist() + [0.0, 0.0, 0.0], self.u[-1])
        self.start = (self.x[0], self.u[0])

    def __call__(self, t: float) -> tuple[list[float], list[float]]:
        if t >= self.t_end:
            return self.end
        if t <= 0.0:
            return self.start
        tr = self.t
        i = bisect_right(tr, t) - 1  # np.searchsorted(tr, t, side="right") - 1
        w = (t - tr[i]) / (tr[i + 1] - tr[i])
        a = 1.0 - w
        xa, xb, ua, ub = self.x[i], self.x[i + 1], self.u[i], self.u[i + 1]
        return (
            [
                a * xa[0] + w * xb[0],
                a * xa[1] + w * xb[1],
                a * xa[2] + w * xb[2],
                a * xa[3] + w * xb[3],
                a * xa[4] + w * xb[4],
                a * xa[5] + w * xb[5],
            ],
            [a * ua[0] + w * ub[0], a * ua[1] + w * ub[1]],
        )


def _rint_times(x: float, r: float) -> float:
    """np.round(x / r) * r for one float (round half to even; a zero keeps x's sign)."""
    n = round(x / r)
    return n * r if n else math.copysign(0.0, x) * r


class LeanPolicy:
    """A :class:`SensedPolicy` of a TrackingController or TVLQRController as one function of
    floats: ``(t, q, qd) -> (fraction U2, fraction U3)``, q and qd the true paper-order
    state (the encoder reads q; qd is used only without encoders)."""

    def __init__(self, sensed: SensedPolicy) -> None:
        ctrl = sensed.controller
        self._tvlqr = type(ctrl) is TVLQRController
        if not (self._tvlqr or type(ctrl) is TrackingController):
            raise TypeError(f"no lean form of {type(ctrl).__name__}")
        if self._tvlqr and np.any(ctrl.ff):  # a hand target offset's feed-forward: the reference loop
            raise TypeError("no lean form of a TVLQRController with a hand target offset")
        self._plan = _Plan(ctrl.trajectory)
        m = ctrl.motor
        self._scale = m.stall_torque * (1.0 - 0.0)  # torque_limits(margin=0)
        self._w0 = m.no_load_speed
        self._gear, self._kt, self._res = m.gear_ratio, m.torque_constant, m.resistance
        self._denom = m.gear_ratio * m.gear_efficiency * m.torque_constant
        self._i_max, self._v_max = m.stall_current, m.rated_voltage
        if self._tvlqr:
            self._neg_k = [-k for k in ctrl.K]  # fresh (2, 6) arrays, as -self.gain(t)
            self._n = ctrl.trajectory.t.size - 1
            self._t_end = self._plan.t_end
            self._dt = float(ctrl.trajectory.t[1] - ctrl.trajectory.t[0])
        else:
            self._kp, self._kd = ctrl.kp.tolist(), ctrl.kd.tolist()
        enc = sensed.encoder
        if enc.planned is not None and enc.planned != ctrl.planned:
            raise TypeError("the encoder's plan is not the controller's")
        self._counts, self._r = enc.counts, enc.resolution_rad
        self._enc_dt, self._alpha = enc.dt, enc.alpha
        self._relative = enc.planned is not None
        self._supply = sensed.supply
        self._delay = sensed.delay_line.delay
        self._whole, self._frac = sensed.delay_line.steps
        self.reset()

    def reset(self) -> None:
        """Start a new episode: forget the previous reading, the filtered rates and the delay FIFO."""
        self._prev: list[float] | None = None
        self._rate = [0.0, 0.0, 0.0]
        self._fifo: collections.deque | None = None

    def __call__(self, t: float, q: list[float], qd: list[float]) -> tuple[float, float]:
        # One function, no helper calls: each block names the reference operation it mirrors.
        x_p, u_p = self._plan(t)  # controller.planned(t)
        if self._counts:  # sensing.Encoder.__call__
            r = self._r
            q = [_rint_times(q[0], r), _rint_times(q[1], r), _rint_times(q[2], r)]  # Encoder.read
            if self._relative:
                dev = [q[0] - x_p[0], q[1] - x_p[1], q[2] - x_p[2]]
                qd_ref = x_p[3:]
            else:
                dev = [q[0] - 0.0, q[1] - 0.0, q[2] - 0.0]
                qd_ref = [0.0, 0.0, 0.0]
            rate, prev = self._rate, self._prev
            if prev is not None:
                dt, a = self._enc_dt, self._alpha
                b = 1.0 - a
                self._rate = rate = [
                    a * rate[0] + b * ((dev[0] - prev[0]) / dt),
                    a * rate[1] + b * ((dev[1] - prev[1]) / dt),
                    a * rate[2] + b * ((dev[2] - prev[2]) / dt),
                ]
            self._prev = dev
            qd = [qd_ref[0] + rate[0], qd_ref[1] + rate[1], qd_ref[2] + rate[2]]
        w2, w3 = qd[1], qd[2]
        if self._tvlqr:  # TVLQRController.torque
            n = self._n
            k = n if t >= self._t_end - 1e-9 else max(0, min(n, int(math.floor(t / self._dt + 1e-6))))
            err = (q[0] - x_p[0], q[1] - x_p[1], q[2] - x_p[2], qd[0] - x_p[3], w2 - x_p[4], w3 - x_p[5])
            # -K(t) (x - x_plan), summed term by term left to right as TVLQRController.feedback
            a, b = self._neg_k[k].tolist()
            fb = [
                a[0] * err[0] + a[1] * err[1] + a[2] * err[2] + a[3] * err[3] + a[4] * err[4] + a[5] * err[5],
                b[0] * err[0] + b[1] * err[1] + b[2] * err[2] + b[3] * err[3] + b[4] * err[4] + b[5] * err[5],
            ]
            u2, u3 = u_p[0] + fb[0], u_p[1] + fb[1]
            scale, w0 = self._scale, self._w0  # np.clip(u, *motor.torque_limits(qd[1:]))
            x2, x3 = w2 / w0, w3 / w0
            m2, m3 = 1.0 - x2, 1.0 - x3
            hi2 = scale * (m2 if not m2 >= 1.0 else 1.0)
            hi3 = scale * (m3 if not m3 >= 1.0 else 1.0)
            m2, m3 = 1.0 + x2, 1.0 + x3
            lo2 = -scale * (m2 if not m2 >= 1.0 else 1.0)
            lo3 = -scale * (m3 if not m3 >= 1.0 else 1.0)
            u2 = lo2 if u2 < lo2 else u2
            u2 = hi2 if u2 > hi2 else u2
            u3 = lo3 if u3 < lo3 else u3
            u3 = hi3 if u3 > hi3 else u3
        else:  # TrackingController.torque
            kp, kd = self._kp, self._kd
            u2 = u_p[0] + kp[0] * (x_p[1] - q[1]) + kd[0] * (x_p[4] - w2)
            u3 = u_p[1] + kp[1] * (x_p[2] - q[2]) + kd[1] * (x_p[5] - w3)
        # motor.drive_voltage, then SensedPolicy's np.clip(volts / supply, -1, 1)
        denom, i_max, v_max, res, kt, gear = (self._denom, self._i_max, self._v_max, self._res, self._kt, self._gear)
        i2, i3 = u2 / denom, u3 / denom
        i2 = -i_max if i2 < -i_max else i2
        i2 = i_max if i2 > i_max else i2
        i3 = -i_max if i3 < -i_max else i3
        i3 = i_max if i3 > i_max else i3
        v2 = res * i2 + kt * (gear * w2)
        v3 = res * i3 + kt * (gear * w3)
        v2 = -v_max if v2 < -v_max else v2
        v2 = v_max if v2 > v_max else v2
        v3 = -v_max if v3 < -v_max else v3
        v3 = v_max if v3 > v_max else v3
        s = self._supply
        c2, c3 = v2 / s, v3 / s
        c2 = -1.0 if c2 < -1.0 else c2
        c2 = 1.0 if c2 > 1.0 else c2
        c3 = -1.0 if c3 < -1.0 else c3
        c3 = 1.0 if c3 > 1.0 else c3
        if not self._delay:  # sensing.DelayLine.__call__
            return c2, c3
        fifo = self._fifo
        if fifo is None:
            whole = self._whole
            self._fifo = fifo = collections.deque([(c2, c3)] * (whole + 2), maxlen=whole + 2)
        fifo.append((c2, c3))
        live = fifo[-1 - self._whole]
        f = self._frac
        if f:
            old = fifo[-2 - self._whole]
            a = 1.0 - f
            live = (a * live[0] + f * old[0], a * live[1] + f * old[1])
        return live


def lean_policy(sensed: SensedPolicy) -> LeanPolicy | None:
    """The lean form of ``sensed``, or None if its controller has none."""
    try:
        return LeanPolicy(sensed)
    except TypeError:
        return None


def supported(env) -> bool:
    """Whether :func:`run` can play ``env``'s episodes: one RK4 physics step per control step,
    dm_control's legacy step (mj_step then mj_step1)."""
    physics = env.physics
    return (
        env.control_timestep() == physics.timestep()
        and bool(physics.legacy_step)
        and physics.model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    )


class FractionPolicy(Protocol):
    """What :func:`run` plays: ``reset()`` before the episode, then ``(t, q, qd) -> (f2, f3)``
    supply fractions from Python-float paper-order state (:class:`LeanPolicy`, or a perturbed one)."""

    def reset(self) -> None:
        """Start a new episode."""

    def __call__(self, t: float, q: list[float], qd: list[float], /) -> tuple[float, float]: ...


def run(env, policy: FractionPolicy) -> bool:
    """Play the episode ``env.reset()`` has just begun (``env`` a swing_grasp environment,
    :func:`supported`) under ``policy`` until dm_control's loop would end it; the outcome is
    ``env.task.outcome``, the model's draw is left applied (the caller restores it, as after
    the reference loop). False if a MuJoCo warning was raised: the reference loop must play
    the episode again (its divergence handling restores the state before the step, which
    this loop does not keep)."""
    policy.reset()
    physics, task = env.physics, env.task
    d, m = physics.data.ptr, physics.model.ptr
    qa = [int(m.joint(n).qposadr[0]) for n in JOINTS]
    va = [int(m.joint(n).dofadr[0]) for n in JOINTS]
    qpos, qvel, ctrl, warnings = d.qpos, d.qvel, d.ctrl, d.warning.number
    v2_max, v3_max = physics.supply_voltage().tolist()
    step_limit = task.time_limit / physics.timestep()  # dm_control's, one sub-step
    mj_step, mj_step1 = mujoco.mj_step, mujoco.mj_step1
    steps = 0
    while True:
        p, v = qpos.tolist(), qvel.tolist()
        f2, f3 = policy(d.time, [p[qa[0]], p[qa[1]], p[qa[2]]], [v[va[0]], v[va[1]], v[va[2]]])
        if not (math.isfinite(f2) and math.isfinite(f3)):
            check_action((f2, f3))  # the reference's StateError
        # physics.set_supply_fractions; the command is inside [-1, 1] already
        ctrl[0] = min(max(f2, -1.0), 1.0) * v2_max
        ctrl[1] = min(max(f3, -1.0), 1.0) * v3_max
        before = warnings.tolist()
        mj_step(m, d)  # physics.step: dm_control's legacy RK4 step
        mj_step1(m, d)
        if warnings.tolist() != before:
            return False
        task.after_step(physics)
        steps += 1
        if steps >= step_limit or task.get_termination(physics) is not None:
            return True  # dm_control's end of an episode


__all__ = ["FractionPolicy", "LeanPolicy", "lean_policy", "run", "supported"]
