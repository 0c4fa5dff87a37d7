"""One episode of the protocol: a controller on ``swing_grasp_exact`` under a :class:`Perturbation`.

The environment is ``suite.load("brachiation", "swing_grasp_exact", ...)``: the paper's
initial posture exactly, at rest (the benchmark starts every episode from one state), the
nominal model, the task's own grasp test and time limit. The controller (``voltage(t, q, qd)``
in the paper's order, ``reset()``: :mod:`brachiation_mj.control`) knows the nominal robot and
reads the true state, except as the perturbation says. Every control step
:class:`PerturbedPolicy`

1. records the true state and hands the controller the state of ``floor(delay / dt)`` steps
   ago, its rates plus Gaussian noise of sigma ``velocity_noise``;
2. turns the controller's armature voltages into the torque the motor would give at the
   joints' true speeds (:func:`brachiation_mj.robot.motor.dcmotor_torque`), passes it
   through the response lag and adds the torque noise, and drives the motor to deliver that
   torque (:func:`brachiation_mj.robot.motor.drive_voltage`: the current limit and the 24 V
   supply bound it, as the benchmark clips to its torque limit); tau_{t-1} is the torque the
   motor delivered. With k = 1 and no torque noise the voltages pass unchanged;
3. puts the pulse torques on the joints (``qfrc_applied``, outside the motors' limits, as the
   benchmark adds them after its clip).

The steps run in :func:`brachiation_mj.studies.lean.run` (the physics' and the task's own
step, without the observation); a MuJoCo warning hands the episode to dm_control's loop. A
model parameter is written into the model before the reset and restored after the episode.
"""

from __future__ import annotations

import collections
import math

import numpy as np

from brachiation_mj.errors import ParameterError
from brachiation_mj.mjcf.conventions import JOINTS
from brachiation_mj.robot.motor import dcmotor_torque, drive_voltage
from brachiation_mj.robot.params import DT, PAPER_MOTOR, MotorParams
from brachiation_mj.sim import scenario as sc
from brachiation_mj.studies import lean
from brachiation_mj.studies.realaigym.criteria import QUANTITIES
from brachiation_mj.studies.realaigym.perturbation import Perturbation


class PerturbedPolicy:
    """``(t, q, qd) -> (f2, f3)`` supply fractions of ``controller`` under ``perturbation``
    (module docstring, steps 1-3), on the physics ``physics`` (for the pulses)."""

    def __init__(
        self, controller, perturbation: Perturbation, physics, dt: float = DT, motor: MotorParams = PAPER_MOTOR
    ) -> None:
        if not isinstance(perturbation, Perturbation):
            raise ParameterError(f"perturbation must be a Perturbation, got {perturbation!r}")
        self.controller = controller
        self.perturbation = perturbation
        self.motor = motor
        self._supply = motor.rated_voltage
        self._physics = physics
        self._steps = int(math.floor(perturbation.delay / dt + 1e-9))
        m = physics.model.ptr
        self._dofs = [int(m.joint(n).dofadr[0]) for n in JOINTS]
        self._torque_path = perturbation.response != 1.0 or perturbation.torque_noise > 0.0
        self.reset()

    @property
    def delay_steps(self) -> int:
        """Control steps the controller's state is behind the true one."""
        return self._steps

    def reset(self) -> None:
        """Start again: the generator from the perturbation's seed, no history, tau_0 = 0."""
        self.rng = np.random.default_rng(self.perturbation.seed)
        self._history: collections.deque = collections.deque(maxlen=self._steps + 1)
        self._tau = np.zeros(2)
        self.controller.reset()
        self._physics.data.qfrc_applied[:] = 0.0

    def __call__(self, t: float, q, qd) -> tuple[float, float]:
        p = self.perturbation
        q = np.asarray(q, dtype=float)
        qd = np.asarray(qd, dtype=float)
        self._history.append((q, qd))
        q_m, qd_m = self._history[0]
        if p.velocity_noise > 0.0:
            qd_m = qd_m + self.rng.normal(0.0, p.velocity_noise, 3)
        volts = np.asarray(self.controller.voltage(t, q_m, qd_m), dtype=float)
        if self._torque_path:
            omega = qd[1:]
            desired = dcmotor_torque(volts, omega, self.motor)
            tau = self._tau + p.response * (desired - self._tau)
            if p.torque_noise > 0.0:
                tau = tau + self.rng.normal(0.0, p.torque_noise, 2)
            volts = drive_voltage(tau, omega, self.motor)
            self._tau = dcmotor_torque(volts, omega, self.motor)
        if p.pulses is not None:
            self._physics.data.qfrc_applied[self._dofs] = p.pulses.torque(t)
        f = np.clip(volts / self._supply, -1.0, 1.0)
        return float(f[0]), float(f[1])


def parameter_draw(parameter: str, value: float) -> sc.Draw:
    """The scenario draw that sets one model parameter (``<body>.<quantity>`` times ``value``,
    or the hook friction to ``value`` N m s) and leaves every other at its nominal value."""
    body_factors = np.ones((len(sc.BODIES), len(QUANTITIES)))
    motor_factors = np.ones((2, 2))
    if parameter == "hook.friction":
        return sc.Draw(body_factors, motor_factors, float(value))
    body, _, quantity = parameter.partition(".")
    if body not in sc.BODIES or quantity not in QUANTITIES:
        raise ParameterError(f"unknown model parameter {parameter!r}")
    body_factors[sc.BODIES.index(body), QUANTITIES.index(quantity)] = value
    return sc.Draw(body_factors, motor_factors, None)


_ENVS: dict[tuple[float, int], object] = {}


def environment(time_limit: float, max_attempts: int = 1):
    """``swing_grasp_exact`` with ``time_limit`` s and ``max_attempts`` swings, one per process
    and pair (reused: each episode starts from the same exact state)."""
    from brachiation_mj import suite

    key = (float(time_limit), int(max_attempts))
    if key not in _ENVS:
        _ENVS[key] = suite.load(
            "brachiation",
            "swing_grasp_exact",
            task_kwargs={"random": 0, "time_limit": key[0], "max_attempts": key[1]},
        )
    return _ENVS[key]


def run(env, controller, perturbation: Perturbation):
    """One episode of ``controller`` under ``perturbation`` on ``env`` (a swing_grasp
    environment); returns the task's :class:`~brachiation_mj.suite.swing.Outcome`. The model
    is nominal again afterwards."""
    physics = env.physics
    saved = None
    if perturbation.parameter is not None:
        saved = sc.apply(physics.model.ptr, parameter_draw(perturbation.parameter, perturbation.value))
    policy = PerturbedPolicy(controller, perturbation, physics, env.control_timestep())
    try:
        env.task.reseed(0)
        env.reset()
        if not lean.supported(env) or not lean.run(env, policy):
            env.task.reseed(0)
            time_step = env.reset()
            policy.reset()
            while not time_step.last():
                time_step = env.step(policy(physics.time(), physics.angles(), physics.velocities()))
        return env.task.outcome
    finally:
        physics.data.qfrc_applied[:] = 0.0
        if saved is not None:
            sc.restore(physics.model.ptr, saved)


__all__ = ["PerturbedPolicy", "environment", "parameter_draw", "run"]
