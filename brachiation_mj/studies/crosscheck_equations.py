"""The proof that the pinned MJCF robot and the paper's eq. 2-9 are the same dynamics.

(The free model on the ladder is checked by :mod:`.crosscheck_ladder`.)

At seeded random states (angles uniform in [-pi, pi), velocities uniform in +-20 rad/s) it
compares, with MuJoCo's contacts disabled (this is about the equations, not the ladder):

- MuJoCo's mass matrix (``mj_fullM``, permuted to the paper's order) against A;
- ``qfrc_bias - qfrc_passive`` (Coriolis, centrifugal, gravity and the friction mu theta')
  against W;
- MuJoCo's ``qacc`` under random shoulder torques against ``dynamics.forward_dynamics``;
- a 0.7 s trajectory under a smooth torque history, MuJoCo's RK4 against analytic RK4 at DT;
- energy over 10 s of free swing with mu = 0, in both models;
- every printed term of eq. 2-9 and eqs. 3-1 .. 3-3 (:mod:`brachiation_mj.robot.printed`), each evaluated
  with every other quantity correct so that each typo shows alone.

Relative errors are max over states of ``|x - ref|`` divided by max over states of ``|ref|``, taken
per matrix entry or vector component and then maximised (a scale-aware relative error that
stays meaningful where a component passes through zero).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from brachiation_mj.checks import Progress, check_seed, report
from brachiation_mj.mjcf.conventions import paper_mass_matrix, set_state, to_mujoco, to_paper
from brachiation_mj.mjcf.loader import load_model
from brachiation_mj.robot import dynamics, printed
from brachiation_mj.robot.params import DT, INITIAL_POSTURE, PAPER_ROBOT, SWING_TIME, RobotParams
from brachiation_mj.studies.tolerance_report import ToleranceReport, tolerance_table

#: Tolerances of the cross-check.
TOLERANCES: dict[str, float] = {
    "mass_matrix_max_rel_err": 1e-10,
    "bias_max_rel_err": 1e-10,
    "forward_dynamics_max_rel_err": 1e-10,
    "trajectory_max_abs_err_rad": 1e-9,
    "energy_drift_rel": 1e-6,
}
#: A printed term whose relative error exceeds this disagrees with MuJoCo.
PRINTED_DISAGREES: float = 1e-8
#: The five typos of docs/paper.md, each with the printed terms that carry it.
KNOWN_TYPOS: tuple[tuple[str, tuple[str, ...], str], ...] = (
    ("eq. 2-9", ("eq. 2-9",), "A multiplies theta' where theta'' belongs"),
    ("A12 = A21", ("A12", "A21"), "l1^2 where a2^2 belongs"),
    ("A13, A31", ("A13", "A31"), "l1^2 for a2^2 and a3^2 (and l1 a3 c23 for l1 a2 c23 in A13)"),
    ("W1", ("W1",), "joint-lump gravity term printed -m0 g l1 sin(theta1); it must be +"),
    ("eqs. 3-2, 3-3", ("eq. 3-2", "eq. 3-3"), "A21, A31 multiply theta1' where theta1'' belongs"),
)
PRINTED_TERMS: tuple[str, ...] = (
    "A11",
    "A12",
    "A13",
    "A21",
    "A22",
    "A23",
    "A31",
    "A32",
    "A33",
    "W1",
    "W2",
    "W3",
    "eq. 2-9",
    "eq. 3-1",
    "eq. 3-2",
    "eq. 3-3",
)
ENERGY_DURATION: float = 10.0
VELOCITY_RANGE: float = 20.0
TORQUE_RANGE: float = 2.0


@dataclass(frozen=True)
class TermError:
    """One printed term's largest relative error against the correct one, and whether it agrees."""

    term: str
    max_rel_err: float
    agrees: bool


@dataclass
class CrosscheckReport(ToleranceReport):
    """Every figure of the cross-check; ``passed`` when each meets its tolerance."""

    states: int
    seed: int
    mass_matrix_max_rel_err: float
    bias_max_rel_err: float
    forward_dynamics_max_rel_err: float
    trajectory_max_abs_err_rad: float
    trajectory_duration_s: float
    energy_drift_rel: float
    energy_drift_rel_mujoco: float
    energy_drift_rel_analytic: float
    printed_terms: list[TermError]
    printed_typos: list[dict]
    unexpected_disagreements: list[str]
    missing_typos: list[str]
    tolerances: dict[str, float] = field(default_factory=lambda: dict(TOLERANCES))

    @property
    def failures(self) -> list[str]:
        """What failed, one sentence each: every error above its tolerance, every printed term
        that disagrees without being a known typo, every known typo not found."""
        out = self.tolerance_failures()
        out += [f"printed term {t} disagrees but is no known typo" for t in self.unexpected_disagreements]
        out += [f"known typo {t} not found" for t in self.missing_typos]
        return out


def rel_err(x: np.ndarray, ref: np.ndarray) -> float:
    """``max |x - ref| / max |ref|`` over the batch (axis 0), maximised over the other axes."""
    x = np.asarray(x, dtype=float)
    ref = np.asarray(ref, dtype=float)
    scale = np.max(np.abs(ref), axis=0)
    err = np.max(np.abs(x - ref), axis=0)
    return float(np.max(err / np.where(scale > 0, scale, 1.0)))


def sample_states(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(q, qd, u, qdd): n seeded random states, shoulder torques and accelerations."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(-math.pi, math.pi, size=(n, 3))
    qd = rng.uniform(-VELOCITY_RANGE, VELOCITY_RANGE, size=(n, 3))
    u = rng.uniform(-TORQUE_RANGE, TORQUE_RANGE, size=(n, 2))
    qdd = rng.uniform(-50.0, 50.0, size=(n, 3))
    return q, qd, u, qdd


def no_contact(model: mujoco.MjModel) -> mujoco.MjModel:
    """``model`` with MuJoCo's contacts disabled (the check is about the equations)."""
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    return model


def mujoco_terms(q, qd, u, qdd, robot: RobotParams = PAPER_ROBOT) -> dict[str, np.ndarray]:
    """MuJoCo's A, W, forward accelerations (under u) and inverse torques (for qdd), paper order."""
    model = no_contact(load_model("torque", robot=robot))
    data = mujoco.MjData(model)
    n = q.shape[0]
    out = {
        "A": np.empty((n, 3, 3)),
        "W": np.empty((n, 3)),
        "qacc": np.empty((n, 3)),
        "U_inverse": np.empty((n, 3)),
    }
    for i in range(n):
        set_state(model, data, q[i], qd[i])
        out["A"][i] = paper_mass_matrix(model, data)
        out["W"][i] = to_paper(data.qfrc_bias - data.qfrc_passive)
        data.ctrl[:] = u[i]
        mujoco.mj_forward(model, data)
        out["qacc"][i] = to_paper(data.qacc)
        data.ctrl[:] = 0.0
        data.qacc[:] = to_mujoco(qdd[i])
        mujoco.mj_inverse(model, data)
        out["U_inverse"][i] = to_paper(data.qfrc_inverse)
    return out


def smooth_torques(t: np.ndarray) -> np.ndarray:
    """The cross-check's torque history (N m): smooth, non-trivial, within the stall torque."""
    w = 2.0 * math.pi / SWING_TIME
    u2 = 0.9 * np.sin(w * t) + 0.3 * np.cos(1.5 * w * t + 0.4)
    u3 = -0.7 * np.sin(0.5 * w * t + 0.2) + 0.4 * np.sin(2.0 * w * t)
    return np.stack([u2, u3], axis=-1)


def trajectory_error(robot: RobotParams = PAPER_ROBOT, duration: float = SWING_TIME) -> float:
    """Max ``|theta_mujoco - theta_analytic|`` (rad) over ``duration`` from the initial posture."""
    nstep = int(round(duration / DT))
    t = np.arange(nstep) * DT
    u = smooth_torques(t)
    q_an, _ = dynamics.simulate(np.array(INITIAL_POSTURE), np.zeros(3), u, DT, robot)
    model = no_contact(load_model("torque", robot=robot))
    data = mujoco.MjData(model)
    set_state(model, data, INITIAL_POSTURE)
    q_mj = np.empty((nstep + 1, 3))
    q_mj[0] = to_paper(data.qpos)
    for k in range(nstep):
        data.ctrl[:] = u[k]
        mujoco.mj_step(model, data)
        q_mj[k + 1] = to_paper(data.qpos)
    return float(np.max(np.abs(q_mj - q_an)))


def energy_drift(robot: RobotParams = PAPER_ROBOT, duration: float = ENERGY_DURATION) -> tuple[float, float]:
    """Relative drift of total energy over a free swing with mu = 0: (MuJoCo, analytic).

    Drift is ``max |E(t) - E(0)|`` divided by the swing's energy scale, the largest kinetic energy
    reached (the energy exchanged between potential and kinetic forms).
    """
    free = robot.replace(mu1=0.0, mu2=0.0, mu3=0.0)
    nstep = int(round(duration / DT))
    model = no_contact(load_model("torque", robot=free))
    data = mujoco.MjData(model)
    set_state(model, data, INITIAL_POSTURE)
    e_mj = np.empty(nstep + 1)
    ke_mj = np.empty(nstep + 1)
    # data.energy is computed by mj_forward (the model enables the energy flag); after
    # mj_step the kinematics are those of the step's start, so recompute them first.
    e_mj[0], ke_mj[0] = data.energy.sum(), data.energy[1]
    for k in range(nstep):
        mujoco.mj_step(model, data)
        mujoco.mj_forward(model, data)
        e_mj[k + 1], ke_mj[k + 1] = data.energy.sum(), data.energy[1]
    q, qd = dynamics.simulate(np.array(INITIAL_POSTURE), np.zeros(3), np.zeros((nstep, 2)), DT, free)
    e_an = dynamics.total_energy(q, qd, free)
    ke_an = dynamics.kinetic_energy(q, qd, free)
    d_mj = float(np.max(np.abs(e_mj - e_mj[0])) / np.max(ke_mj))
    d_an = float(np.max(np.abs(e_an - e_an[0])) / np.max(ke_an))
    return d_mj, d_an


def printed_term_errors(q, qd, u, qdd, truth: dict[str, np.ndarray], robot: RobotParams) -> list[TermError]:
    """Each printed term against MuJoCo, every other quantity taken correct."""
    A_p = printed.printed_mass_matrix(q, robot)
    W_p = printed.printed_bias_forces(q, qd, robot)
    A, W = truth["A"], truth["W"]
    errs: dict[str, float] = {}
    for i in range(3):
        for j in range(3):
            errs[f"A{i + 1}{j + 1}"] = rel_err(A_p[:, i, j], A[:, i, j])
        errs[f"W{i + 1}"] = rel_err(W_p[:, i], W[:, i])
    errs["eq. 2-9"] = rel_err(printed.printed_eq_2_9(A, W, qd, qdd), truth["U_inverse"])
    qacc = truth["qacc"]  # accelerations under U = (0, U2, U3)
    errs["eq. 3-1"] = rel_err(printed.printed_eq_3_1(A, W, qacc), qacc[:, 0])
    errs["eq. 3-2"] = rel_err(printed.printed_eq_3_2(A, W, qd, qacc), u[:, 0])
    errs["eq. 3-3"] = rel_err(printed.printed_eq_3_3(A, W, qd, qacc), u[:, 1])
    return [TermError(t, errs[t], errs[t] <= PRINTED_DISAGREES) for t in PRINTED_TERMS]


def run(
    states: int = 1000,
    seed: int = 0,
    robot: RobotParams = PAPER_ROBOT,
    progress: Progress | None = None,
) -> CrosscheckReport:
    """Run the whole cross-check; ``progress(done, total, stage)`` as each of its 4 stages starts."""
    if not isinstance(states, int) or states < 1:
        raise ValueError(f"states must be a positive integer, got {states!r}")
    seed = check_seed("seed", seed)
    stages = ("random states", "trajectory", "energy", "printed equations")

    def step(name: str) -> None:
        report(progress, stages.index(name), len(stages), name)

    step("random states")
    q, qd, u, qdd = sample_states(states, seed)
    truth = mujoco_terms(q, qd, u, qdd, robot)
    mass_err = rel_err(dynamics.mass_matrix(q, robot), truth["A"])
    bias_err = rel_err(dynamics.bias_forces(q, qd, robot), truth["W"])
    fd_err = rel_err(dynamics.forward_dynamics(q, qd, u, robot), truth["qacc"])
    step("trajectory")
    traj_err = trajectory_error(robot)
    step("energy")
    d_mj, d_an = energy_drift(robot)
    step("printed equations")
    terms = printed_term_errors(q, qd, u, qdd, truth, robot)
    by_name = {t.term: t for t in terms}
    typo_terms = {m for _, members, _ in KNOWN_TYPOS for m in members}
    typos, missing = [], []
    for name, members, what in KNOWN_TYPOS:
        if all(not by_name[m].agrees for m in members):
            typos.append(
                {
                    "term": name,
                    "max_rel_err": max(by_name[m].max_rel_err for m in members),
                    "printed_terms": list(members),
                    "what": what,
                }
            )
        else:
            missing.append(name)
    unexpected = [t.term for t in terms if not t.agrees and t.term not in typo_terms]
    return CrosscheckReport(
        states=states,
        seed=seed,
        mass_matrix_max_rel_err=mass_err,
        bias_max_rel_err=bias_err,
        forward_dynamics_max_rel_err=fd_err,
        trajectory_max_abs_err_rad=traj_err,
        trajectory_duration_s=SWING_TIME,
        energy_drift_rel=max(d_mj, d_an),
        energy_drift_rel_mujoco=d_mj,
        energy_drift_rel_analytic=d_an,
        printed_terms=terms,
        printed_typos=typos,
        unexpected_disagreements=unexpected,
        missing_typos=missing,
    )


def format_table(report: CrosscheckReport) -> str:
    """A readable table of the report (for the command line and the demo report)."""
    rows = [
        ("mass matrix A, max rel. error", "mass_matrix_max_rel_err"),
        ("bias forces W, max rel. error", "bias_max_rel_err"),
        ("forward dynamics, max rel. error", "forward_dynamics_max_rel_err"),
        (f"{report.trajectory_duration_s:g} s trajectory, max |d theta| (rad)", "trajectory_max_abs_err_rad"),
        (f"{ENERGY_DURATION:g} s free swing, energy drift (rel.)", "energy_drift_rel"),
    ]
    title = f"Cross-check of the MJCF robot against eq. 2-9 ({report.states} random states, seed {report.seed})"
    lines = [
        f"  (energy drift: MuJoCo {report.energy_drift_rel_mujoco:.2e}, analytic "
        f"{report.energy_drift_rel_analytic:.2e})",
        "",
        f"Printed equations (a term disagrees above {PRINTED_DISAGREES:.0e}):",
        f"{'term':<10} {'max rel. error':>15}  verdict",
    ]
    for t in report.printed_terms:
        lines.append(f"{t.term:<10} {t.max_rel_err:>15.2e}  {'agrees' if t.agrees else 'TYPO'}")
    lines.append("")
    lines.append(f"Typos found: {len(report.printed_typos)} (docs/paper.md lists {len(KNOWN_TYPOS)})")
    for typo in report.printed_typos:
        lines.append(f"  {typo['term']:<14} {typo['max_rel_err']:.2e}  {typo['what']}")
    for name in report.missing_typos:
        lines.append(f"  MISSING: {name}")
    for name in report.unexpected_disagreements:
        lines.append(f"  UNEXPECTED: {name}")
    return tolerance_table(report, title, rows, 38, lines)


__all__ = [
    "ENERGY_DURATION",
    "KNOWN_TYPOS",
    "PRINTED_DISAGREES",
    "PRINTED_TERMS",
    "TOLERANCES",
    "TORQUE_RANGE",
    "VELOCITY_RANGE",
    "CrosscheckReport",
    "TermError",
    "energy_drift",
    "format_table",
    "mujoco_terms",
    "no_contact",
    "printed_term_errors",
    "rel_err",
    "run",
    "sample_states",
    "smooth_torques",
    "trajectory_error",
]
