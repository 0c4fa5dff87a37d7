"""The paper's step 6 in MuJoCo: replay a planned swing open-loop, or track it with the motors.

- :func:`replay`: the planned torques, open-loop, on the ideal-torque model ("torque"
  variant): how far the angles drift from the plan and where hook2_tip is at T.
- :func:`track`: a tracking controller (TVLQR by default, or ``controller="pd"``: the
  feed-forward plus PD :class:`~brachiation_mj.control.tracking.TrackingController`) on the
  dcmotor model, voltages computed at every physics step: hook2_tip's distance to bar_target's axis and its
  speed at T.

Contacts stay on in both (the bars are part of the world); every robot-bar contact during
the swing is reported. Link 2's hand lets go of bar_rear by the hand rule of
:mod:`brachiation_mj.mjcf.hands`, applied through :class:`brachiation_mj.sim.hands.Hand` exactly
as the dm_control task applies it: open (hook2 and arm2_collision make no contact) from the
start, closed again at the first step at which hook2_tip is ``HAND2.release_distance_m`` from
bar_rear's axis with neither geom touching it. It arrives on bar_target closed, through the
hook's mouth. The swing runs at the model's timestep.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from brachiation_mj.control.tracking import DEFAULT_KD, DEFAULT_KP, TrackingController
from brachiation_mj.mjcf.conventions import ACTUATORS, BARS, COLLISION_GEOMS, set_state, to_paper
from brachiation_mj.mjcf.hands import HAND2
from brachiation_mj.mjcf.loader import Variant, load_model
from brachiation_mj.planning.trajectory import Trajectory
from brachiation_mj.robot.motor import dcmotor_torque
from brachiation_mj.sim.hands import Hand

#: The bar link 2's hand lets go of at the start.
_REAR = "bar_rear"


@dataclass(frozen=True)
class Contact:
    """A robot collision geom in MuJoCo's contact list with a bar after a step."""

    time_s: float
    robot_geom: str
    bar: str
    depth_m: float  # penetration (positive) at that step


@dataclass(frozen=True)
class VerificationResult:
    """What MuJoCo did with a planned swing. Distances in m, speeds in m/s, angles in rad."""

    mode: str  # "replay" (ideal torques, open loop) or "track" (dcmotor, feedback)
    T_s: float  # the swing's duration T
    hook2_tip_m: tuple[float, float]  # (x, z) at T, bar_pivot's axis at the origin
    hook2_distance_m: float  # to bar_target's axis, in the plane of motion
    hook2_speed_mps: float
    max_angle_error_rad: tuple[float, float, float]  # |theta - theta_plan|, paper order
    saturation_fraction: float  # steps at which a motor could not give the asked torque
    contacts: tuple[Contact, ...]
    release_time_s: float | None  # when link 2's hand closed again (None: never released)
    t: np.ndarray = field(repr=False)
    q: np.ndarray = field(repr=False)
    qd: np.ndarray = field(repr=False)
    torque: np.ndarray = field(repr=False)  # (U2, U3) delivered at the joints
    ctrl: np.ndarray = field(repr=False)  # what was written to data.ctrl (V or N m)

    @property
    def contact_happened(self) -> bool:
        """Whether any robot geom touched a bar during the swing."""
        return bool(self.contacts)

    def contacts_summary(self) -> dict[str, Any]:
        """The contacts per (robot geom, bar) pair: first and last time (s), deepest penetration
        (m) and the number of steps in contact."""
        pairs: dict[str, dict[str, float]] = {}
        for c in self.contacts:
            key = f"{c.robot_geom}-{c.bar}"
            rec = pairs.setdefault(key, {"first_t": c.time_s, "last_t": c.time_s, "max_depth_m": 0.0, "steps": 0})
            rec["last_t"] = c.time_s
            rec["max_depth_m"] = max(rec["max_depth_m"], c.depth_m)
            rec["steps"] += 1
        return pairs

    def to_dict(self) -> dict[str, Any]:
        """The result as JSON-ready values (distances in m, speeds in m/s, angles in rad)."""
        return {
            "mode": self.mode,
            "T": self.T_s,
            "hook2_tip_m": list(self.hook2_tip_m),
            "hook2_distance_m": self.hook2_distance_m,
            "hook2_speed_mps": self.hook2_speed_mps,
            "max_angle_error_rad": list(self.max_angle_error_rad),
            "saturation_fraction": self.saturation_fraction,
            "contact_happened": self.contact_happened,
            "contacts": self.contacts_summary(),
        }


def _robot_bar_contacts(model, data, t: float, ids: dict[int, str], bars: dict[int, str]) -> list[Contact]:
    out = []
    for c in data.contact[: data.ncon]:
        g1, g2 = int(c.geom1), int(c.geom2)
        if g1 in bars:
            g1, g2 = g2, g1
        if g1 in ids and g2 in bars:
            out.append(Contact(t, ids[g1], bars[g2], float(-c.dist)))
    return out


def _run(trajectory: Trajectory, variant: Variant, ctrl_fn) -> tuple:
    from brachiation_mj.planning.gaps import check_swing_task_gap

    check_swing_task_gap(trajectory, "the verification")
    model = load_model(variant, trajectory.robot, trajectory.motor)
    data = mujoco.MjData(model)
    set_state(model, data, trajectory.q[0], trajectory.qd[0])
    dt = model.opt.timestep
    n = int(round(trajectory.T / dt))
    ids = {mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, g): g for g in COLLISION_GEOMS}
    bars = {mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, b): b for b in BARS}
    act = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, a) for a in ACTUATORS]
    t = np.arange(n + 1) * dt
    q = np.empty((n + 1, 3))
    qd = np.empty((n + 1, 3))
    torque = np.zeros((n + 1, 2))
    ctrl = np.zeros((n + 1, 2))
    contacts: list[Contact] = []
    q[0], qd[0] = to_paper(data.qpos), to_paper(data.qvel)
    hand = Hand(HAND2, model, data)
    hand.open()  # link 2's hand has just let go of bar_rear
    mujoco.mj_forward(model, data)
    release_time = None
    for k in range(n):
        # the task's check after its step k is this one before step k + 1 (the same state)
        if release_time is None and hand.released_from(_REAR):
            release_time = float(t[k])
            hand.close()  # ready to catch bar_target
        ctrl[k] = ctrl_fn(k, t[k], q[k], qd[k])
        data.ctrl[act] = ctrl[k]
        mujoco.mj_step(model, data)
        # joint torques of (U2, U3): qfrc_actuator in MuJoCo order (theta1, theta3, theta2)
        torque[k] = to_paper(data.qfrc_actuator)[1:]
        q[k + 1], qd[k + 1] = to_paper(data.qpos), to_paper(data.qvel)
        contacts += _robot_bar_contacts(model, data, t[k + 1], ids, bars)
    ctrl[n], torque[n] = ctrl[n - 1], torque[n - 1]
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "hook2_tip")
    pos = data.site_xpos[site].copy()
    vel = np.zeros(6)
    mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_SITE, site, vel, 0)
    target = data.xpos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "bar_target")]
    dist = float(np.hypot(pos[0] - target[0], pos[2] - target[2]))
    speed = float(np.linalg.norm(vel[3:]))
    return (model, t, q, qd, torque, ctrl, contacts, (float(pos[0]), float(pos[2])), dist, speed, release_time)


def _errors(trajectory: Trajectory, t: np.ndarray, q: np.ndarray) -> tuple[float, float, float]:
    plan = np.stack([np.interp(t, trajectory.t, trajectory.q[:, i]) for i in range(3)], axis=-1)
    err = np.max(np.abs(q - plan), axis=0)
    return float(err[0]), float(err[1]), float(err[2])


def replay(trajectory: Trajectory) -> VerificationResult:
    """Planned torques open-loop on the ideal-torque model (held over each step at the step's
    midpoint value, the average of the two samples)."""
    u = trajectory.u
    u_mid = np.vstack([0.5 * (u[:-1] + u[1:]), u[-1:]])
    dt = trajectory.t[1] - trajectory.t[0]
    n_plan = trajectory.t.size

    def ctrl_fn(k, t, q, qd):
        i = min(int(round(t / dt)), n_plan - 1)
        return u_mid[i]

    model, t, q, qd, torque, ctrl, contacts, tip, dist, speed, release = _run(trajectory, "torque", ctrl_fn)
    return VerificationResult(
        "replay",
        trajectory.T,
        tip,
        dist,
        speed,
        _errors(trajectory, t, q),
        0.0,
        tuple(contacts),
        release,
        t,
        q,
        qd,
        torque,
        ctrl,
    )


def track(
    trajectory: Trajectory,
    kp: tuple[float, float] = DEFAULT_KP,
    kd: tuple[float, float] = DEFAULT_KD,
    controller: str = "tvlqr",
) -> VerificationResult:
    """Track ``trajectory`` on the dcmotor model for its duration T with ``controller``
    (``tvlqr``, the default, or ``pd``: feed-forward + PD with gains ``kp``, ``kd``);
    voltages recomputed at every physics step."""
    from brachiation_mj.checks import check_choice
    from brachiation_mj.control import choice

    if check_choice("controller", controller, choice.CONTROLLERS) == "pd":
        tracker = TrackingController(trajectory, trajectory.motor, kp, kd)
    else:
        tracker = choice.make(controller, trajectory)
    asked: list[np.ndarray] = []  # torque asked at each step, N m

    def ctrl_fn(k, t, q, qd):
        asked.append(tracker.torque(t, q, qd))
        return tracker.voltage(t, q, qd)

    model, t, q, qd, torque, ctrl, contacts, tip, dist, speed, release = _run(trajectory, "dcmotor", ctrl_fn)
    n = t.size - 1
    # saturation: the drive's quasi-static torque at the step's start differs from the ask
    delivered = dcmotor_torque(ctrl[:n], qd[:n, 1:], trajectory.motor)
    sat = np.any(np.abs(delivered - np.asarray(asked)[:n]) > 1e-6, axis=1)
    return VerificationResult(
        "track",
        trajectory.T,
        tip,
        dist,
        speed,
        _errors(trajectory, t, q),
        float(np.mean(sat)),
        tuple(contacts),
        release,
        t,
        q,
        qd,
        torque,
        ctrl,
    )


__all__ = ["Contact", "VerificationResult", "replay", "track"]
