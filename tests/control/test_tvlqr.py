"""TVLQR along the least-effort swing: gains, zero-error feed-forward, correcting a bad start."""

import math

import mujoco
import numpy as np
import pytest

from brachiation_mj.control import tvlqr
from brachiation_mj.control.tracking import TrackingController
from brachiation_mj.errors import ParameterError
from brachiation_mj.mjcf import conventions, loader
from brachiation_mj.robot import kinematics
from brachiation_mj.robot.motor import drive_voltage, torque_limits


@pytest.fixture(scope="module")
def traj(least_effort):
    return least_effort.trajectory


@pytest.fixture(scope="module")
def lin(traj):
    return tvlqr.linearize(traj)


@pytest.fixture(scope="module")
def ctrl(traj, lin):
    return tvlqr.TVLQRController(traj, linearization=lin)


def test_linearization_predicts_a_perturbed_step(traj, lin):
    """A_k dx + B_k du predicts MuJoCo's next state to second order (1e-4 dx, 1e-3 N m)."""
    A, B = lin
    model = loader.load_model("torque")
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    data = mujoco.MjData(model)
    k = len(traj.t) // 2
    rng = np.random.default_rng(0)
    dx = rng.normal(size=6) * 1e-4
    du = rng.normal(size=2) * 1e-3

    def step(x, u):
        mujoco.mj_resetData(model, data)
        data.qpos[:] = conventions.to_mujoco(x[:3])
        data.qvel[:] = conventions.to_mujoco(x[3:])
        data.ctrl[:] = u
        mujoco.mj_step(model, data)
        return np.concatenate([conventions.to_paper(data.qpos), conventions.to_paper(data.qvel)])

    x = np.concatenate([traj.q[k], traj.qd[k]])
    u = traj.u[k]
    predicted = step(x, u) + A[k] @ dx + B[k] @ du
    assert np.max(np.abs(step(x + dx, u + du) - predicted)) < 1e-7
    # the passive theta1'' is moved by the torques only through the coupling, but it is moved
    assert np.all(np.abs(B[k][3]) > 1e-3)


def test_gains_finite_bounded_and_held_after_T(ctrl, traj):
    K = ctrl.K
    assert K.shape == (len(traj.t), 2, 6)
    assert np.all(np.isfinite(K))
    # a 1 mrad angle error asks at most 0.1 N m (6 % of the 1.784 N m stall torque);
    # a 0.1 rad/s rate error at most 0.25 N m
    assert np.max(np.abs(K[:, :, :3])) < 100.0
    assert np.max(np.abs(K[:, :, 3:])) < 2.5
    # theta1 (passive) is fed back: the PD ignores it
    assert np.max(np.abs(K[:, :, 0])) > 1.0
    T = float(traj.t[-1])
    np.testing.assert_array_equal(ctrl.gain(T + 0.3), K[-2])
    np.testing.assert_array_equal(ctrl.gain(T), K[-1])
    np.testing.assert_array_equal(ctrl.gain(0.0), K[0])


def test_cost_to_go_positive_definite(ctrl):
    eig = np.linalg.eigvalsh(ctrl.P[0])
    assert eig.min() > 0
    # the terminal cost sees the hand: 1 mm of hand error costs 1 (position scale 1 mm)
    J = tvlqr.hand_jacobian(ctrl.trajectory.q[-1], ctrl.trajectory.qd[-1], ctrl.trajectory.robot)
    dq = np.linalg.pinv(J[:2, :3]) @ np.array([0.001, 0.0])
    x = np.concatenate([dq, np.zeros(3)])
    assert x @ ctrl.Qf @ x == pytest.approx(1.0 + tvlqr.TERMINAL_REGULARIZATION * dq @ dq, rel=1e-6)


def test_hand_jacobian_matches_kinematics(traj):
    q = traj.q[100]
    qd = traj.qd[100]
    J = tvlqr.hand_jacobian(q, qd, traj.robot)
    dq = np.array([1e-6, -2e-6, 1.5e-6])
    moved = kinematics.hook2(q + dq, traj.robot) - kinematics.hook2(q, traj.robot)
    np.testing.assert_allclose(J[:2, :3] @ dq, moved, atol=1e-11)
    np.testing.assert_allclose(J[2:, 3:], J[:2, :3], atol=1e-8)


def test_zero_error_gives_feed_forward(ctrl, traj):
    """On the plan (at samples, between them, after T) the command is the feed-forward."""
    T = float(traj.t[-1])
    for k in (0, 37, 160, len(traj.t) - 1):
        np.testing.assert_array_equal(ctrl.planned(float(traj.t[k]))[0], traj.q[k])
    for t in (0.0, 0.074, 0.3211, T, T + 0.2):
        q, qd, u = ctrl.planned(t)
        np.testing.assert_array_equal(ctrl.feedback(t, q, qd), np.zeros(2))
        lower, upper = torque_limits(qd[1:])
        expected = np.clip(u, lower, upper)
        assert np.max(np.abs(expected - u)) < 1e-6  # the plan is inside the envelope
        np.testing.assert_array_equal(ctrl.torque(t, q, qd), expected)
        np.testing.assert_array_equal(ctrl.voltage(t, q, qd), drive_voltage(expected, qd[1:]))


def test_torque_saturated_to_the_envelope(ctrl, traj):
    k = int(np.argmax(np.abs(ctrl.K[:-1, :, 1]).max(axis=1)))  # the stiffest step
    t, q, qd = float(traj.t[k]), traj.q[k], traj.qd[k]
    for dq in (np.array([0.0, 0.1, 0.1]), np.array([0.0, -0.1, -0.1])):
        raw = traj.u[k] + ctrl.feedback(t, q + dq, qd)
        u = ctrl.torque(t, q + dq, qd)
        lower, upper = torque_limits(qd[1:])
        assert np.any((raw > upper) | (raw < lower))  # the feedback asks too much
        np.testing.assert_array_equal(u, np.clip(raw, lower, upper))


def _hand_error_at_T(controller, traj, dq):
    model = loader.load_model("dcmotor")
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    data = mujoco.MjData(model)
    conventions.set_state(model, data, traj.q[0] + dq)
    for _ in range(len(traj.t) - 1):
        data.ctrl[:] = controller.voltage(data.time, conventions.to_paper(data.qpos), conventions.to_paper(data.qvel))
        mujoco.mj_step(model, data)
    q = conventions.to_paper(data.qpos)
    return float(np.linalg.norm(kinematics.hook2(q) - kinematics.hook2(traj.q[-1])))


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_corrects_a_bad_start_better_than_pd(ctrl, traj, sign):
    """A start 1 deg off in theta1: the PD leaves the hand 4.4-4.6 mm from where the plan puts
    it at T (link 1's error survives); TVLQR brings it within 1.5 mm."""
    dq = np.array([sign * math.radians(1.0), 0.0, 0.0])
    pd = _hand_error_at_T(TrackingController(traj), traj, dq)
    lqr = _hand_error_at_T(ctrl, traj, dq)
    assert 0.004 < pd < 0.005
    assert lqr < 0.0015
    assert lqr < pd / 3


def _hand_end(controller, traj):
    """The hand's (x, z) at T minus the plan's, ideal torque sources from the exact start."""
    model = loader.load_model("torque")
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    data = mujoco.MjData(model)
    conventions.set_state(model, data, traj.q[0])
    for _ in range(len(traj.t) - 1):
        data.ctrl[:] = controller.torque(data.time, conventions.to_paper(data.qpos), conventions.to_paper(data.qvel))
        mujoco.mj_step(model, data)
    return kinematics.hook2(conventions.to_paper(data.qpos)) - kinematics.hook2(traj.q[-1])


def test_hand_target_offset_seats_the_bar_in_the_hook(ctrl, traj, lin):
    """The seat offset: 2.5 mm from the bar's axis away from the finger, which at the final
    posture lies 20 deg above +x (45 deg off link 2's axis). The affine LQR ends the swing
    2.1-2.3 mm along it (ideal torques, exact start; without it 0.02 mm from the plan's end);
    the feed-forward is linear in the offset and zero without one."""
    u = tvlqr.finger_direction(traj)
    np.testing.assert_allclose(u, [math.cos(math.radians(20.0)), math.sin(math.radians(20.0))], atol=1e-9)
    offset = tvlqr.seat_offset(traj)
    np.testing.assert_allclose(offset, -tvlqr.SEAT_DEPTH * u, rtol=1e-12)
    seated = tvlqr.TVLQRController(traj, linearization=lin, hand_target_offset_m=offset)
    np.testing.assert_array_equal(seated.K, ctrl.K)
    np.testing.assert_array_equal(ctrl.ff, np.zeros_like(ctrl.ff))
    twice = tvlqr.TVLQRController(traj, linearization=lin, hand_target_offset_m=2 * offset)
    np.testing.assert_allclose(twice.ff, 2 * seated.ff, rtol=1e-9, atol=1e-12)
    # after T the feedback's reference is the terminal cost's minimum, the plan's end moved by
    # the offset: there the command is the held feed-forward
    J = tvlqr.hand_jacobian(traj.q[-1], traj.qd[-1], traj.robot)
    p, v = tvlqr.HAND_POSITION_SCALE, tvlqr.HAND_SPEED_SCALE
    W = np.diag([p**-2, p**-2, v**-2, v**-2])
    e_star = np.linalg.solve(seated.Qf, J.T @ W @ np.r_[offset, 0.0, 0.0])
    np.testing.assert_allclose(J[:2] @ e_star, offset, atol=1e-6)
    T = float(traj.t[-1])
    np.testing.assert_allclose(seated.feedback(T + 0.1, traj.q[-1] + e_star[:3], np.zeros(3)), np.zeros(2), atol=1e-12)
    plain_end, seated_end = _hand_end(ctrl, traj), _hand_end(seated, traj)
    assert np.linalg.norm(plain_end) < 5e-5
    depth = -float(seated_end @ u)  # past the axis, away from the finger
    assert 0.0021 < depth < 0.0025
    assert np.linalg.norm(seated_end - offset) < 0.0007
    with pytest.raises(ParameterError, match="hand_target_offset_m"):
        tvlqr.TVLQRController(traj, linearization=lin, hand_target_offset_m=(0.001, math.nan))
    with pytest.raises(ParameterError, match="terminal"):
        tvlqr.TVLQRController(traj, linearization=lin, terminal=np.eye(6), hand_target_offset_m=offset)
    with pytest.raises(ParameterError, match="depth"):
        tvlqr.seat_offset(traj, -0.001)


def test_bad_parameters(traj, lin):
    with pytest.raises(ParameterError, match="state_weights"):
        tvlqr.TVLQRController(traj, state_weights=(1, 1, 1), linearization=lin)
    with pytest.raises(ParameterError, match="torque_weight"):
        tvlqr.TVLQRController(traj, torque_weight=0.0, linearization=lin)
    with pytest.raises(ParameterError, match="hand_position_scale|position_scale"):
        tvlqr.TVLQRController(traj, hand_position_scale=-1.0, linearization=lin)
    with pytest.raises(ParameterError, match="linearization"):
        tvlqr.TVLQRController(traj, linearization=(lin[0][:-1], lin[1]))
    with pytest.raises(ParameterError, match="trajectory"):
        tvlqr.TVLQRController("swing.npz")


def test_realistic_episode_pd_misses_tvlqr_grasps(ctrl, traj):
    """Seed 12 of the realistic scenario (studies.robustness; the task draws the model since
    the randomize option, so seed 1000's draw changed): the PD's hand passes the bar (time
    limit), TVLQR grasps; the same seed gives the same episode again."""
    from brachiation_mj.sim import scenario as sc
    from brachiation_mj.studies import robustness

    pd = robustness.run_episode(TrackingController(traj), sc.REALISTIC, 12)
    lqr = robustness.run_episode(ctrl, sc.REALISTIC, 12)
    assert pd.status == "time_limit"
    assert lqr.status == "grasped"
    assert lqr.tip_distance_m <= 0.005 and lqr.impact_speed_mps <= 0.2
    again = robustness.run_episode(ctrl, sc.REALISTIC, 12)
    assert (again.status, again.time_s, again.tip_distance_m, again.impact_speed_mps) == (
        lqr.status,
        lqr.time_s,
        lqr.tip_distance_m,
        lqr.impact_speed_mps,
    )


def test_make_controller_names_a_bad_controller():
    from brachiation_mj.studies import robustness

    with pytest.raises(ParameterError, match="controller"):
        robustness.make_controller("mpc", None)
