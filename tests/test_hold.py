"""The hold between two swings (control/hold.py) and the gait's dwell with it (sim/gait.py)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from brachiation_mj.control import hold
from brachiation_mj.errors import ParameterError
from brachiation_mj.mjcf import free
from brachiation_mj.mjcf.conventions import ACTUATORS, to_mujoco, to_paper
from brachiation_mj.robot.motor import drive_voltage
from brachiation_mj.robot.params import INITIAL_POSTURE, PAPER_MOTOR, PAPER_ROBOT
from brachiation_mj.sim import gait
from brachiation_mj.sim import traversal as tv


def _held(q):
    """The free ladder model with hand 1 on bar 1 and hand 2 on bar 0 (both equalities on),
    at posture ``q`` (paper order, at rest)."""
    model = tv.ladder_model(tv.ladder_geometry(3))
    data = mujoco.MjData(model)
    trav = tv.Traversal(model, data, 3)
    data.qpos[list(free.HINGE_DOFS)] = to_mujoco(np.asarray(q, dtype=float))
    trav.start()
    trav.hands[2].grasp(tv.bar_name(0))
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
    # the body about the shoulder: m3 g a3 sin(phi3) / (I3 + m3 a3^2), the arms held
    assert free_fall == pytest.approx(-p.m3 * p.g * p.a3 * math.sin(d) / (p.I3 + p.m3 * p.a3**2), rel=0.02)
    held = _body_acceleration(model, data, hold.braking_voltage(u))
    assert abs(held) < 1e-3 * abs(free_fall)
    # at rest the bare R i is the current drive's voltage
    np.testing.assert_allclose(hold.braking_voltage(u), drive_voltage(u, np.zeros(2)), rtol=1e-14, atol=1e-15)


def test_hold_torque_bad_input():
    with pytest.raises(ParameterError, match="q_hold"):
        hold.hold_torque(np.zeros((2, 3)))
    np.testing.assert_array_equal(hold.braking_voltage([50.0, -50.0]),
                                  [PAPER_MOTOR.resistance * PAPER_MOTOR.stall_current,
                                   -PAPER_MOTOR.resistance * PAPER_MOTOR.stall_current])


def test_gait_dwell_shorts_the_windings_and_brakes_the_body(gait_plans):
    """The plans' rest postures hang the body vertically: the hold's voltages are zero, both
    hands. In a 4-bar run (both hands catch, 1 dwell between swings) the motors get 0 V from
    the catch to the next release, the dwell draws under 0.1 mJ (7 uJ: the meter's step, the
    force of a step's start times the speed of its end), and the windings' back-EMF slows the body's
    swing left from the early catch."""
    for p in gait_plans:
        assert gait.tracker_for(p).hold_voltage == (0.0, 0.0)
    volts, speed, energy = [], [], []

    def watch(model, data, trav):
        if trav.phase == tv.DWELL:
            volts.append(data.ctrl.tolist())
            qd = to_paper(data.qvel[list(free.HINGE_DOFS)])
            speed.append(abs(qd[0] + qd[2]))
            energy.append(trav.meter.totals.electrical_energy_j)

    res = gait.run_gait(4, seed=0, frame_callback=watch)
    assert res.reached_end, res.outcome.message
    assert len(volts) == 50  # the dwell: 0.1 s of 2 ms steps
    assert volts[1:] == [[0.0, 0.0]] * 49  # the first: the catch's step, still the tracker's
    assert energy[-1] - energy[0] < 1e-4
    assert 0.2 < speed[-1] < 0.6 * speed[0]
    swings = sum(s.energy_j for s in res.outcome.swings)
    assert 0.0 <= res.outcome.electrical_energy_j - swings < 1e-4
