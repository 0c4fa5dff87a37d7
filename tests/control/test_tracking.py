"""Tracking in MuJoCo with the dcmotor model, and the open-loop replay."""

import numpy as np
import pytest

from brachiation_mj.control.tracking import TrackingController
from brachiation_mj.errors import ParameterError
from brachiation_mj.sim import verification


@pytest.fixture(scope="module")
def traj(least_effort):
    return least_effort.trajectory


def test_track_reaches_bar(traj):
    r = verification.track(traj)
    assert r.hook2_distance_m < 0.005
    assert r.hook2_speed_mps < 0.05
    # the only contact is the hook's finger arriving on bar_target during the last 0.1 s (it
    # slides onto the bar through the hook's mouth), pressing less than 1 mm into it (MuJoCo's
    # soft contact under the hand's load; a pass through the bar would be 28 mm)
    assert r.contacts
    for c in r.contacts:
        assert (c.robot_geom, c.bar) == ("hook2", "bar_target") and c.time_s >= r.T_s - 0.1, c
        assert c.depth_m < 1e-3
    assert r.saturation_fraction == 0.0


def test_replay_follows_plan(traj):
    r = verification.replay(traj)
    assert max(r.max_angle_error_rad) < 1e-3
    assert r.hook2_distance_m < 1e-3


def test_controller_is_feedforward_on_plan(traj):
    c = TrackingController(traj)
    k = 100
    np.testing.assert_allclose(c.torque(traj.t[k], traj.q[k], traj.qd[k]), traj.u[k], atol=1e-12)
    q = traj.q[k] + np.array([0.0, 0.01, 0.0])
    assert c.torque(traj.t[k], q, traj.qd[k])[0] == pytest.approx(traj.u[k, 0] - c.kp[0] * 0.01)


def test_bad_gains(traj):
    with pytest.raises(ParameterError, match="kp"):
        TrackingController(traj, kp=(-1.0, 1.0))
