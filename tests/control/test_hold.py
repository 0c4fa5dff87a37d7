"""The hold between two swings (control/hold.py) and the gait's dwell with it (sim/gait.py)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from brachiation_mj.control import hold
from brachiation_mj.errors import ParameterError
from brachiation_mj.mjcf import free
from brachiation_mj.mjcf import ladder_model as lm
from brachiation_mj.mjcf.conventions import ACTUATORS, to_mujoco, to_paper
from brachiation_mj.robot.motor import drive_voltage
from brachiation_mj.robot.params import INITIAL_POSTURE, PAPER_MOTOR, PAPER_ROBOT
from brachiation_mj.sim import gait, swing_tracker
from brachiation_mj.sim import traversal as tv


def _held(q):
    """The free ladder model with hand 1 on bar 1 and hand 2 on bar 0 (both equalities on),
    at posture ``q`` (paper order, at rest)."""
    model = lm.ladder_model(lm.ladder_geometry(3))
    data = mujoco.MjData(model)
    trav = tv.Traversal(model, data, 3)
    data.qpos[list(free.HINGE_DOFS)] = to_mujoco(np.asarray(q, dtype=float))
    trav.start()
    trav.hands[2].grasp(lm.bar_name(0))
    trav.hands[2].open()
    return model, data


def _body_acceleration(model, data, volts) -> float:
    """phi3'' = theta1'' + theta3'' (rad/s^2) at rest under armature voltages ``volts``."""
    for name, v in zip(ACTUATORS, volts):
        data.ctrl[model.actuator(name).id] = v
    mujoco.mj_forward(model, data)
    qdd = to_paper(data.qacc[list(free.HINGE_DOFS)])
    return float(qdd[0] + qdd[2])


def test_hold_torque_balances_the_tilted_body_in_the_closed_chain():
    """Both hooks pinned at the start posture, the body tilted 0.3 rad (theta3 + 0.3, theta2
    - 0.3: the arms stay): U3 - U2 = m3 g a3 sin(phi3), U2 + U3 = 0; as bare R i voltages on
    the MuJoCo model the body's acceleration drops from its gravity's (13 rad/s^2) to 0."""
    d = 0.3
    q = np.array(INITIAL_POSTURE) + np.array([0.0, -d, d])
    u = hold.hold_torque(q)
    p = PAPER_ROBOT
    assert u[0] + u[1] == 0.0
    assert u[1] - u[0] == pytest.approx(p.m3 * p.g * p.a3 * math.sin(q[0] + q[2]), rel=1e-12)
    model, data = _held(q)
    free_fall = _body_acceleration(model, data, (0.0, 0.0))
    # the body about the shoulder: m3 g a3 sin(phi3) / (I3 + m3 a3^2), the arms held (here
    # 3.2e-5 relative: the hooks' soft equalities leave 1e-4 of a free acceleration)
    assert free_fall == pytest.approx(-p.m3 * p.g * p.a3 * math.sin(d) / (p.I3 + p.m3 * p.a3**2), rel=1e-4)
    held = _body_acceleration(model, data, hold.braking_voltage(u))
    assert abs(held) < 1e-3 * abs(free_fall)
    # at rest the bare R i is the current drive's voltage
    np.testing.assert_allclose(hold.braking_voltage(u), drive_voltage(u, np.zeros(2)), rtol=1e-14, atol=1e-15)


def test_hold_torque_bad_input():
    with pytest.raises(ParameterError, match="q_hold"):
        hold.hold_torque(np.zeros((2, 3)))
    np.testing.assert_array_equal(
        hold.braking_voltage([50.0, -50.0]),
        [PAPER_MOTOR.resistance * PAPER_MOTOR.stall_current, -PAPER_MOTOR.resistance * PAPER_MOTOR.stall_current],
    )


def test_hold_gains_settle_the_body_within_the_dwell():
    """kp, kd put both poles of the body's angle at -20 1/s (with gravity's m3 g a3 and the two
    windings' braking); in MuJoCo, both hooks pinned, a body tilted 0.02 or 0.1 rad and held
    by the PD (bare R i, true state, 2 ms steps) is at 0.401 of its tilt after 0.1 s: the
    continuous critically damped 3 e^-2 = 0.406 to 1.2 % (the steps). The arms do not move
    (the constraint carries the PD's reaction)."""
    kp, kd = hold.hold_gains()
    p = PAPER_ROBOT
    np.testing.assert_allclose(
        np.roots([hold.body_inertia(), kd + 2 * hold.winding_damping(), kp + p.m3 * p.g * p.a3]),
        [-20.0, -20.0],
        rtol=1e-6,
    )
    q_hold = np.array(INITIAL_POSTURE)
    body = hold.BodyHold(q_hold)
    assert (body.kp, body.kd) == (kp, kd)
    np.testing.assert_allclose(body.voltage((0.3, -0.2)), hold.braking_voltage([0.3, -0.2]), rtol=1e-15)
    for d in (0.02, 0.1):
        model, data = _held(q_hold + np.array([0.0, -d, d]))
        act = [model.actuator(a).id for a in ACTUATORS]
        for _ in range(50):
            q, qd = (to_paper(x[list(free.HINGE_DOFS)]) for x in (data.qpos, data.qvel))
            data.ctrl[act] = body.voltage(body.torque(q, qd))
            mujoco.mj_step(model, data)
        q = to_paper(data.qpos[list(free.HINGE_DOFS)])
        assert (q[0] + q[2] - q_hold[0] - q_hold[2]) / d == pytest.approx(3.0 * math.exp(-2.0), rel=0.02)
        assert abs(q[0] - q_hold[0]) < 1e-7 and abs(q.sum() - q_hold.sum()) < 1e-7
    with pytest.raises(ParameterError, match="bandwidth"):
        hold.hold_gains(bandwidth=0.0)


def test_body_turn_moves_the_held_body_into_a_tilted_start():
    """BodyTurn: the reference is a quintic from phi_from to q_to's phi3 (at rest at both ends,
    the midpoint halfway), after it the torque is BodyHold's at q_to; in MuJoCo, both hooks
    pinned, the body turned from hanging to -0.4 rad in TURN_TIME (0.3 s, bare R i, true
    state, 2 ms steps) is within 0.2 mrad of it and slower than 5 mrad/s after the dwell's 0.1 s
    more (here 0.08 mrad, 1.6 mrad/s), never 2 mrad off the reference on the way (1.05),
    and the arms do not move."""
    q_hold = np.array(INITIAL_POSTURE)
    q_to = q_hold + np.array([0.0, 0.4, -0.4])
    turn = hold.BodyTurn(0.0, q_to)
    assert turn.duration == hold.TURN_TIME == 0.3 and turn.phi_to == pytest.approx(-0.4, abs=1e-15)
    assert turn.reference(0.0) == (0.0, 0.0, 0.0)
    assert turn.reference(0.15) == pytest.approx((-0.2, -0.4 * 1.875 / 0.3, 0.0), abs=1e-12)
    end = hold.BodyHold(q_to)
    q, qd = q_to + np.array([0.0, -0.01, 0.01]), np.array([0.0, 0.1, -0.3])
    np.testing.assert_allclose(turn.torque(0.5, q, qd), end.torque(q, qd), rtol=1e-12, atol=1e-15)
    model, data = _held(q_hold)
    act = [model.actuator(a).id for a in ACTUATORS]
    worst = 0.0
    for k in range(int(round((hold.TURN_TIME + 0.1) / model.opt.timestep))):
        q, qd = (to_paper(x[list(free.HINGE_DOFS)]) for x in (data.qpos, data.qvel))
        worst = max(worst, abs(q[0] + q[2] - turn.reference(data.time)[0]))
        data.ctrl[act] = hold.braking_voltage(turn.torque(data.time, q, qd))
        mujoco.mj_step(model, data)
    q, qd = (to_paper(x[list(free.HINGE_DOFS)]) for x in (data.qpos, data.qvel))
    assert abs(q[0] + q[2] + 0.4) < 2e-4 and abs(qd[0] + qd[2]) < 5e-3 and worst < 2e-3
    assert abs(q[0] - q_hold[0]) < 1e-7 and abs(q.sum() - q_hold.sum()) < 1e-7
    with pytest.raises(ParameterError, match="duration"):
        hold.BodyTurn(0.0, q_to, duration=0.0)
    with pytest.raises(ParameterError, match="phi_from"):
        hold.BodyTurn(math.nan, q_to)


def test_gait_dwell_holds_the_body_for_the_next_swing(gait_plans):
    """A 4-bar run (both hands catch, one dwell): from the catch to the release the motors get
    the hold's voltages; the body, still swinging at 1.9 rad/s at the early catch, starts the
    next swing 32 mrad and 0.28 rad/s from its plan's start (the arms exactly there), and the
    dwell draws 0.030 J (the rest of the plan drew 0.26 J per dwell, 8-bar run)."""
    energy, speed, start = [], [], []

    def watch(model, data, trav):
        q, qd = (to_paper(x[list(free.HINGE_DOFS)]) for x in (data.qpos, data.qvel))
        if trav.phase == tv.DWELL:
            energy.append(trav.meter.totals.electrical_energy_j)
            speed.append(abs(qd[0] + qd[2]))
        if "swing" in trav.events:
            start.append((q, qd))

    res = gait.run_gait(4, seed=0, frame_callback=watch)
    assert res.reached_end, res.outcome.message
    assert len(energy) == 50  # the dwell: 0.1 s of 2 ms steps
    assert 0.02 < energy[-1] - energy[0] < 0.04
    swings = sum(s.energy_j for s in res.outcome.swings)
    assert res.outcome.electrical_energy_j - swings == pytest.approx(energy[-1] - energy[0], abs=1e-4)
    assert speed[0] > 1.5
    tracker = swing_tracker.tracker_for(res.plans[1])
    vq, vqd = tracker.view_state(*start[0])
    err, rate = vq - res.plans[1].trajectory.q[0], vqd - res.plans[1].trajectory.qd[0]
    assert abs(err[0]) < 1e-7 and abs(err[1] + err[2]) < 1e-7  # the arms: the bars hold them
    assert abs(err[2]) < 0.035 and abs(rate[2]) < 0.3
