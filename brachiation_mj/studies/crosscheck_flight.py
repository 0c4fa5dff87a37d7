"""The free robot in flight against its equations: ``brachiation-mj crosscheck --flight``.

MuJoCo's free model (:mod:`brachiation_mj.mjcf.free`, the ``torque`` variant, contacts off, no
hand holding) against :mod:`brachiation_mj.robot.flight` at seeded random states and shoulder
torques: the 5 x 5 mass matrix (``mj_fullM``), the bias forces (``qfrc_bias``) and the forward
accelerations, in the coordinates (x, z, theta1, theta2, theta3) with (x, z) hook 1's tip.
A released hand's hook friction is measured too: after :func:`~brachiation_mj.mjcf.free.hold`
and then :func:`~brachiation_mj.mjcf.free.release`, or :func:`~brachiation_mj.mjcf.free.reset`,
MuJoCo's passive force must be zero (no hook friction in flight).
:func:`run_flight` gathers them in a :class:`FlightCrosscheckReport`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from brachiation_mj.checks import check_int, check_seed
from brachiation_mj.mjcf.conventions import PAPER_FROM_MJ
from brachiation_mj.robot import flight
from brachiation_mj.robot.params import PAPER_ROBOT, RobotParams
from brachiation_mj.studies.crosscheck_equations import TORQUE_RANGE, VELOCITY_RANGE, no_contact, rel_err
from brachiation_mj.studies.tolerance_report import ToleranceReport, tolerance_table

#: Tolerances of the flight cross-check (relative, :func:`~.crosscheck_equations.rel_err`; the
#: released hand's friction torque in N m).
FLIGHT_TOLERANCES: dict[str, float] = {
    "mass_matrix_max_rel_err": 1e-9,
    "bias_max_rel_err": 1e-9,
    "forward_dynamics_max_rel_err": 1e-9,
    "released_hook_friction_max_nm": 0.0,
}
#: Range (m, m/s) of the random root positions and velocities (hook 1's tip).
ROOT_RANGE: float = 1.0
ROOT_VELOCITY_RANGE: float = 5.0


@dataclass
class FlightCrosscheckReport(ToleranceReport):
    """MuJoCo's free robot in flight against :mod:`brachiation_mj.robot.flight`."""

    states: int
    seed: int
    mass_matrix_max_rel_err: float
    bias_max_rel_err: float
    forward_dynamics_max_rel_err: float
    released_hook_friction_max_nm: float  # largest |qfrc_passive| after hold + release / reset
    tolerances: dict[str, float] = field(default_factory=lambda: dict(FLIGHT_TOLERANCES))


def sample_flight_states(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q, qd, u): n seeded random flight states (x, z, theta1, theta2, theta3), their rates and
    shoulder torques (U2, U3), in the ranges of :func:`~.crosscheck_equations.sample_states`
    for the angles and :data:`ROOT_RANGE`, :data:`ROOT_VELOCITY_RANGE` for hook 1's tip."""
    rng = np.random.default_rng(seed)
    q = np.concatenate([rng.uniform(-ROOT_RANGE, ROOT_RANGE, (n, 2)), rng.uniform(-math.pi, math.pi, (n, 3))], axis=1)
    qd = np.concatenate(
        [
            rng.uniform(-ROOT_VELOCITY_RANGE, ROOT_VELOCITY_RANGE, (n, 2)),
            rng.uniform(-VELOCITY_RANGE, VELOCITY_RANGE, (n, 3)),
        ],
        axis=1,
    )
    u = rng.uniform(-TORQUE_RANGE, TORQUE_RANGE, size=(n, 2))
    return q, qd, u


def flight_model(robot: RobotParams = PAPER_ROBOT) -> mujoco.MjModel:
    """The free model in flight: the ``torque`` variant, contacts off, no hand holding."""
    from brachiation_mj.mjcf import free

    return no_contact(free.load_free_model("torque", robot=robot))


def flight_dofs(model: mujoco.MjModel) -> np.ndarray:
    """Indices into the free model's qpos / qvel / qacc of (x, z, theta1, theta2, theta3)."""
    from brachiation_mj.mjcf import free

    slides = [int(model.joint(name).dofadr[0]) for name in free.ROOT_SLIDES]
    return np.array(slides + [free.HINGE_DOFS[k] for k in PAPER_FROM_MJ])


def mujoco_flight_terms(q, qd, u, robot: RobotParams = PAPER_ROBOT) -> dict[str, np.ndarray]:
    """MuJoCo's mass matrix, bias forces and accelerations in flight at n states (q, qd, u of
    :func:`sample_flight_states`), in flight order: ``{"M": (n, 5, 5), "W": (n, 5), "qdd": (n, 5)}``."""
    model = flight_model(robot)
    data = mujoco.MjData(model)
    idx = flight_dofs(model)
    n = q.shape[0]
    out = {"M": np.empty((n, 5, 5)), "W": np.empty((n, 5)), "qdd": np.empty((n, 5))}
    full = np.empty((model.nv, model.nv))
    for i in range(n):
        data.qpos[idx], data.qvel[idx] = q[i], qd[i]
        data.ctrl[:] = u[i]
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, full)
        out["M"][i] = full[np.ix_(idx, idx)]
        out["W"][i] = (data.qfrc_bias - data.qfrc_passive)[idx]
        out["qdd"][i] = data.qacc[idx]
    return out


def released_hook_friction(robot: RobotParams = PAPER_ROBOT, rate: float = 3.0) -> float:
    """The largest ``|qfrc_passive|`` (N m) of the free model in flight with every hinge turning at
    ``rate`` (rad/s), after each hand held a bar and then was let go (``free.release``) or the
    data reset (``free.reset``): zero when a released hand carries no hook friction."""
    from brachiation_mj.mjcf import free

    model = flight_model(robot)
    data = mujoco.MjData(model)
    worst = 0.0
    for hand in free.HANDS:
        for let_go in (lambda: free.release(model, data, hand), lambda: free.reset(model, data)):
            free.hold(model, data, hand, "bar_pivot")
            let_go()
            data.qvel[list(free.HINGE_DOFS)] = rate
            mujoco.mj_forward(model, data)
            worst = max(worst, float(np.max(np.abs(data.qfrc_passive))))
    return worst


def run_flight(states: int = 1000, seed: int = 0, robot: RobotParams = PAPER_ROBOT) -> FlightCrosscheckReport:
    """The flight cross-check at ``states`` seeded random states (see :data:`FLIGHT_TOLERANCES`)."""
    states = check_int("states", states, low=1)
    seed = check_seed("seed", seed)
    q, qd, u = sample_flight_states(states, seed)
    truth = mujoco_flight_terms(q, qd, u, robot)
    return FlightCrosscheckReport(
        states=states,
        seed=seed,
        mass_matrix_max_rel_err=rel_err(flight.mass_matrix(q, robot), truth["M"]),
        bias_max_rel_err=rel_err(flight.bias_forces(q, qd, robot), truth["W"]),
        forward_dynamics_max_rel_err=rel_err(flight.forward_dynamics(q, qd, u, robot), truth["qdd"]),
        released_hook_friction_max_nm=released_hook_friction(robot),
    )


def format_flight_table(rep: FlightCrosscheckReport) -> str:
    """A readable table of the flight cross-check."""
    rows = [
        ("mass matrix Mf (5 x 5), max rel. error", "mass_matrix_max_rel_err"),
        ("bias forces Wf, max rel. error", "bias_max_rel_err"),
        ("accelerations under (U2, U3), max rel. error", "forward_dynamics_max_rel_err"),
        ("released hand's hook friction (N m)", "released_hook_friction_max_nm"),
    ]
    title = f"Free robot in flight vs robot.flight ({rep.states} random states, seed {rep.seed})"
    return tolerance_table(rep, title, rows, 46)


__all__ = [
    "FLIGHT_TOLERANCES",
    "FlightCrosscheckReport",
    "flight_dofs",
    "flight_model",
    "format_flight_table",
    "mujoco_flight_terms",
    "released_hook_friction",
    "run_flight",
    "sample_flight_states",
]
