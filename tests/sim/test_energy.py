"""The motors' energy bookkeeping against MuJoCo's own energy and the stall law."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from brachiation_mj.mjcf.conventions import set_state
from brachiation_mj.mjcf.loader import load_model
from brachiation_mj.robot.params import INITIAL_POSTURE, PAPER_MOTOR, PAPER_ROBOT
from brachiation_mj.sim.energy import EnergyMeter, cost_of_transport


def test_stalled_motor_draws_v_squared_over_r():
    m = load_model()
    d = mujoco.MjData(m)
    set_state(m, d, INITIAL_POSTURE)
    d.ctrl[:] = [12.0, -6.0]
    mujoco.mj_forward(m, d)  # at rest: no back-EMF, i = V / R (below the current limit)
    meter = EnergyMeter(m)
    p_el, p_cu, p_mech = meter.powers(d)
    R = PAPER_MOTOR.resistance
    np.testing.assert_allclose(p_el, [144.0 / R, 36.0 / R], rtol=1e-12)
    np.testing.assert_allclose(p_cu, p_el, rtol=1e-12)
    np.testing.assert_allclose(p_mech, 0.0, atol=1e-15)


def test_motor_work_equals_the_change_of_mechanical_energy():
    """With the hook's friction and the contacts off (the resting hand would drag on its bar),
    what the motors deliver is what the robot gains."""
    m = load_model(robot=PAPER_ROBOT.replace(mu1=0.0))
    m.opt.timestep = 0.0005
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    d = mujoco.MjData(m)
    set_state(m, d, INITIAL_POSTURE)
    meter = EnergyMeter(m)
    e0 = d.energy.sum()
    for k in range(800):  # 0.4 s of a smooth voltage history
        t = k * m.opt.timestep
        d.ctrl[:] = [6.0 * np.sin(9.0 * t), -4.0 * np.sin(7.0 * t + 0.3)]
        mujoco.mj_step(m, d)
        mujoco.mj_forward(m, d)  # d.energy and actuator_force of the new state (see README)
        meter.update(d, m.opt.timestep)
    gained = d.energy.sum() - e0
    assert abs(gained) > 0.05  # the motors did something
    # a right-endpoint rule of the work: O(dt) accurate (1.0e-3 at 2 ms, 2.2e-4 at 0.5 ms)
    assert meter.totals.net_work_j == pytest.approx(gained, rel=3e-4)
    t = meter.totals
    assert t.net_electrical_energy_j == pytest.approx(t.copper_loss_j + t.net_work_j, rel=1e-12)
    assert t.electrical_energy_j >= t.net_electrical_energy_j and t.positive_work_j >= t.net_work_j


def test_cost_of_transport():
    assert cost_of_transport(9.81, 2.0, 0.5) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="distance_m must be > 0"):
        cost_of_transport(1.0, 1.0, 0.0)
