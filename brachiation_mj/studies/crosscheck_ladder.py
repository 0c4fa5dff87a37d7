"""The free model on the ladder against the pinned one: ``brachiation-mj crosscheck --ladder``.

Either hand holding, the free model's accelerations at seeded random states against the pinned
model's (:func:`floating_qacc_errors`), and a tracked swing's landing point on the free model
against the pinned one's (:func:`track_free`); :func:`run_ladder` gathers them in a
:class:`LadderCrosscheckReport`. (The pinned model against the paper's equations:
:mod:`.crosscheck_equations`.)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from brachiation_mj.checks import Progress, check_int, check_seed, report
from brachiation_mj.errors import ModelFileError
from brachiation_mj.mjcf.conventions import ACTUATORS, to_mujoco, to_paper
from brachiation_mj.robot import dynamics
from brachiation_mj.robot.params import PAPER_ROBOT, RobotParams
from brachiation_mj.studies.crosscheck_equations import no_contact, rel_err, sample_states
from brachiation_mj.studies.tolerance_report import ToleranceReport, tolerance_table

if TYPE_CHECKING:
    from brachiation_mj.mjcf.hands import HandSpec

#: Tolerances of the ladder cross-check: the hold equality is soft (MuJoCo's impedance stops at
#: 0.9999, which leaves a few 1e-4 of relative acceleration), the landing point within 0.5 mm.
LADDER_TOLERANCES: dict[str, float] = {
    "floating_qacc_max_rel_err_hand1": 1e-3,
    "floating_qacc_max_rel_err_hand2": 1e-3,
    "landing_difference_m": 5e-4,
}


@dataclass
class LadderCrosscheckReport(ToleranceReport):
    """The free model against the pinned chain: accelerations with either hand holding, and
    where a tracked swing lands. Positions (x, z) in m from bar_pivot's axis."""

    states: int
    seed: int
    floating_qacc_max_rel_err_hand1: float
    floating_qacc_max_rel_err_hand2: float
    landing_difference_m: float
    landing_pinned_m: tuple[float, float]
    landing_free_m: tuple[float, float]
    swing_T_s: float
    hold_constraint_max_m: float  # largest distance of hand 1's tip from bar_pivot's axis in the swing
    solref: tuple[float, float]
    solimp: tuple[float, ...]
    tolerances: dict[str, float] = field(default_factory=lambda: dict(LADDER_TOLERANCES))

    def to_dict(self) -> dict:
        """The report as JSON-ready values (its pairs as lists), with ``passed`` and ``failures``."""
        d = super().to_dict()
        d["landing_pinned_m"] = list(self.landing_pinned_m)
        d["landing_free_m"] = list(self.landing_free_m)
        d["solref"] = list(self.solref)
        d["solimp"] = list(self.solimp)
        return d


def _hand2_from_hand1(q, qd, robot: RobotParams) -> tuple[np.ndarray, np.ndarray]:
    """Hand 2's position (x, z) and velocity relative to hand 1 (eqs. 2-1 .. 2-8's geometry)."""
    from brachiation_mj.robot import kinematics

    phi = kinematics.link_angles(q)
    w = np.stack([qd[..., 0], qd[..., 0] + qd[..., 1] + qd[..., 2]], axis=-1)
    pos = kinematics.hook2(q, robot)
    vel = (
        robot.l1 * np.stack([np.cos(phi[..., 0]), np.sin(phi[..., 0])], axis=-1) * w[..., :1]
        + robot.l2 * np.stack([np.cos(phi[..., 1]), np.sin(phi[..., 1])], axis=-1) * w[..., 1:]
    )
    return pos, vel


def free_model_accelerations(hand: HandSpec, q, qd, u, robot: RobotParams = PAPER_ROBOT) -> np.ndarray:
    """The free model's (theta1'', theta2'', theta3'') with ``hand`` holding bar_pivot, contacts
    off, at n states (q, qd: paper order, the robot's own angles) under shoulder torques u (N m).

    The root is placed so that the holding hand's tip is on the bar's axis and at rest.
    """
    from brachiation_mj.mjcf import free

    model = no_contact(free.load_free_model("torque", robot=robot))
    data = mujoco.MjData(model)
    free.hold(model, data, hand, "bar_pivot")
    hinges = list(free.HINGE_DOFS)
    q, qd, u = np.asarray(q, float), np.asarray(qd, float), np.asarray(u, float)
    if hand == free.HAND2:
        rel, rel_v = _hand2_from_hand1(q, qd, robot)
        root, root_v = -rel, -rel_v
    else:
        root, root_v = np.zeros((q.shape[0], 2)), np.zeros((q.shape[0], 2))
    out = np.empty_like(q)
    for i in range(q.shape[0]):
        data.qpos[:2], data.qvel[:2] = root[i], root_v[i]
        data.qpos[hinges], data.qvel[hinges] = to_mujoco(q[i]), to_mujoco(qd[i])
        data.ctrl[:] = u[i]
        mujoco.mj_forward(model, data)
        out[i] = to_paper(data.qacc[hinges])
    return out


def floating_qacc_errors(states: int = 1000, seed: int = 0, robot: RobotParams = PAPER_ROBOT) -> tuple[float, float]:
    """Max relative error of the free model's joint accelerations (:func:`rel_err`) at
    ``states`` seeded random states: hand 1 holding against eq. 2-9
    (``dynamics.forward_dynamics``); hand 2 holding against eq. 2-9 for ``robot.mirrored()``
    at the mirrored state (:func:`~brachiation_mj.robot.params.mirror_state`; the shoulder
    torques seen from hand 2 are (-U3, -U2))."""
    from brachiation_mj.mjcf import free
    from brachiation_mj.robot.params import mirror_state

    q, qd, u, _ = sample_states(states, seed)
    a1 = free_model_accelerations(free.HAND1, q, qd, u, robot)
    err1 = rel_err(a1, dynamics.forward_dynamics(q, qd, u, robot))
    a2 = free_model_accelerations(free.HAND2, q, qd, u, robot)
    mq, mqd = mirror_state(q, qd)
    _, ma2 = mirror_state(q, a2)  # accelerations map as velocities do (the map is affine in q)
    mu = np.stack([-u[:, 1], -u[:, 0]], axis=-1)
    err2 = rel_err(ma2, dynamics.forward_dynamics(mq, mqd, mu, robot.mirrored()))
    return err1, err2


def track_free(trajectory, kp=None, kd=None) -> tuple[tuple[float, float], float]:
    """Track ``trajectory`` on the free dcmotor model with hand 1 holding bar_pivot, as
    :func:`brachiation_mj.sim.verification.track` does on the pinned one (same controller, same
    hand-opening rule, contacts on). Returns hook2_tip's (x, z) at T (m) and the largest
    distance of hook1_tip from bar_pivot's axis during the swing (m)."""
    from brachiation_mj.control.tracking import DEFAULT_KD, DEFAULT_KP, TrackingController
    from brachiation_mj.mjcf import free
    from brachiation_mj.robot.params import HAND_RELEASE_DISTANCE

    controller = TrackingController(trajectory, trajectory.motor, kp or DEFAULT_KP, kd or DEFAULT_KD)
    model = free.load_free_model("dcmotor", trajectory.robot, trajectory.motor)
    data = mujoco.MjData(model)
    free.hold(model, data, free.HAND1, "bar_pivot")
    hinges = list(free.HINGE_DOFS)
    data.qpos[hinges] = to_mujoco(trajectory.q[0])
    data.qvel[hinges] = to_mujoco(trajectory.qd[0])
    mujoco.mj_forward(model, data)
    hook2 = model.geom("hook2").id
    contype = int(model.geom_contype[hook2])
    tip2 = model.site("hook2_tip").id
    rear = np.array(model.body("bar_rear").pos)[[0, 2]]
    if np.any(model.body("bar_pivot").pos) or np.any(model.site("hook1_tip").pos):
        raise ModelFileError("track_free expects hook1_tip at arm1's origin on bar_pivot's axis")
    act = [model.actuator(a).id for a in ACTUATORS]
    n = int(round(trajectory.T / model.opt.timestep))
    released, drift = False, 0.0
    for k in range(n):
        if not released and np.linalg.norm(data.site_xpos[tip2][[0, 2]] - rear) > HAND_RELEASE_DISTANCE:
            released = True
        model.geom_contype[hook2] = contype if released else 0
        t = k * model.opt.timestep
        data.ctrl[act] = controller.voltage(t, to_paper(data.qpos[hinges]), to_paper(data.qvel[hinges]))
        mujoco.mj_step(model, data)
        # hook1_tip is arm1's origin, which the slides move from bar_pivot's axis (kept off
        # data.site_xpos, which mj_step leaves at the step's start, as verification reads it)
        drift = max(drift, float(np.hypot(data.qpos[0], data.qpos[1])))
    mujoco.mj_forward(model, data)
    pos = data.site_xpos[tip2]
    return (float(pos[0]), float(pos[2])), drift


def run_ladder(
    states: int = 1000,
    seed: int = 0,
    trajectory=None,
    progress: Progress | None = None,
) -> LadderCrosscheckReport:
    """The free model's cross-check (see :data:`LADDER_TOLERANCES`). ``trajectory``: the swing
    to track, by default the least-effort swing of ``planning.collocation.solve(T="auto")``
    (solved here, a few seconds). ``progress(done, total, what)`` after each of 4 stages."""
    from brachiation_mj.mjcf import free
    from brachiation_mj.sim import verification

    states = check_int("states", states, low=1)
    seed = check_seed("seed", seed)
    report(progress, 0, 4, "hand 1 and hand 2 accelerations")
    err1, err2 = floating_qacc_errors(states, seed, PAPER_ROBOT)
    report(progress, 1, 4, "least-effort swing")
    if trajectory is None:
        from brachiation_mj.planning import collocation

        trajectory = collocation.solve(T="auto").trajectory
    report(progress, 2, 4, "tracked swing, pinned model")
    pinned = verification.track(trajectory, controller="pd").hook2_tip_m  # as track_free
    report(progress, 3, 4, "tracked swing, free model")
    landed, drift = track_free(trajectory)
    report(progress, 4, 4, "done")
    return LadderCrosscheckReport(
        states=states,
        seed=seed,
        floating_qacc_max_rel_err_hand1=err1,
        floating_qacc_max_rel_err_hand2=err2,
        landing_difference_m=float(np.hypot(landed[0] - pinned[0], landed[1] - pinned[1])),
        landing_pinned_m=pinned,
        landing_free_m=landed,
        swing_T_s=float(trajectory.T),
        hold_constraint_max_m=drift,
        solref=free.HOLD_SOLREF,
        solimp=tuple(free.HOLD_SOLIMP),
    )


def format_ladder_table(rep: LadderCrosscheckReport) -> str:
    """A readable table of the ladder cross-check."""
    rows = [
        ("hand 1 holds: qacc vs eq. 2-9, max rel. error", "floating_qacc_max_rel_err_hand1"),
        ("hand 2 holds: qacc vs mirrored eq. 2-9", "floating_qacc_max_rel_err_hand2"),
        (f"tracked swing (T = {rep.swing_T_s:.3f} s): landing difference (m)", "landing_difference_m"),
    ]
    title = f"Free model on the ladder vs the pinned chain ({rep.states} random states, seed {rep.seed})"
    details = [
        f"  hook2_tip at T: pinned ({rep.landing_pinned_m[0]:.6f}, {rep.landing_pinned_m[1]:.6f}) m, "
        f"free ({rep.landing_free_m[0]:.6f}, {rep.landing_free_m[1]:.6f}) m; hand 1 off its bar "
        f"by at most {rep.hold_constraint_max_m * 1e6:.3f} um",
        f"  hold equality: solref {list(rep.solref)}, solimp {list(rep.solimp)}",
    ]
    return tolerance_table(rep, title, rows, 46, details)


__all__ = [
    "LADDER_TOLERANCES",
    "LadderCrosscheckReport",
    "floating_qacc_errors",
    "format_ladder_table",
    "free_model_accelerations",
    "run_ladder",
    "track_free",
]
