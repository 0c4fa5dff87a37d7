"""Grasp detection of the suite task: scripted motions near the bars, and the reference policy.

Placements put hook2_tip at a chosen point near a bar with the body vertical (theta3 =
-theta1), by planar two-link inverse kinematics, and give it a chosen velocity through the
site Jacobian. Whether a geom touches a bar is MuJoCo's contact detection, never a distance.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from brachiation_mj import suite
from brachiation_mj.errors import ParameterError
from brachiation_mj.robot.params import PAPER_ROBOT, bar_spacing
from brachiation_mj.suite import swing as B

X = bar_spacing()
L = PAPER_ROBOT.l1  # = l2
FINGER = 0.014  # hook2's axis beyond hook2_tip (m), from the MJCF


def _placement(tip_xz):
    """Paper-order q with hook2_tip at ``tip_xz`` and the body hanging vertically."""
    p = np.asarray(tip_xz, dtype=float)
    r = np.linalg.norm(p)
    mid = p / 2.0
    h = math.sqrt(L**2 - (r / 2.0) ** 2)
    perp = np.array([p[1], -p[0]]) / r
    s = min(mid + h * perp, mid - h * perp, key=lambda v: v[1])  # shoulder below the chord
    theta1 = math.atan2(s[0], -s[1])
    phi2 = math.atan2(p[0] - s[0], -(p[1] - s[1]))
    theta3 = -theta1
    return np.array([theta1, phi2 - theta1 - theta3, theta3])


def place_hand(env, tip_xz, velocity_xz=(0.0, 0.0)) -> None:
    """Place the robot (after a reset) with hook2_tip at ``tip_xz`` moving at ``velocity_xz``."""
    physics = env.physics
    q = _placement(tip_xz)
    physics.set_paper_state(q, np.zeros(3))
    physics.forward()
    m, d = physics.model.ptr, physics.data.ptr
    jacp = np.zeros((3, m.nv))
    mujoco.mj_jacSite(m, d, jacp, None, m.site("hook2_tip").id)
    qvel = np.linalg.pinv(jacp[[0, 2]]) @ np.asarray(velocity_xz, dtype=float)
    d.qvel[:] = qvel
    physics.forward()
    np.testing.assert_allclose(physics.hand_position(), tip_xz, atol=1e-9)
    np.testing.assert_allclose(physics.hand_velocity(), velocity_xz, atol=1e-9)


def arm_direction(env) -> tuple[np.ndarray, np.ndarray]:
    """(f, n): the unit vector from hook2_tip to the finger's axis (x, z), and its normal.

    With hook2_tip on a bar's axis the finger touches the bar (14 mm from the tip); moving
    the tip by a along f leaves the finger a clear of the bar."""
    physics = env.physics
    finger = physics.named.data.geom_xpos["hook2"][[0, 2]]
    f = finger - physics.hand_position()
    f = f / np.linalg.norm(f)
    return f, np.array([f[1], -f[0]])


@pytest.fixture()
def env():
    return suite.load("brachiation", "swing_grasp_exact")


def test_blow_against_the_wrong_bar_fails(env):
    # After the release the robot swings back about hook 1 (theta1' < 0): hook2 rises
    # into bar_rear from 35 mm below at 0.8 m/s.
    env.reset()
    tip = np.array([-X, 0.0]) + np.array([0.0, -0.035])
    place_hand(env, tip, (0.0, 0.8))
    for _ in range(100):
        ts = env.step(np.zeros(2))
        if ts.last():
            break
    out = env.task.outcome
    assert ts.last() and ts.discount == 0.0
    assert (out.status, out.part, out.bar) == (B.WRONG_BAR, "hook2", "bar_rear")
    # the finger (14 mm beyond the tip, up-left of it, 23 mm from the bar's axis) meets the
    # bar's underside after about 10 mm of rise at 0.8 m/s: about 13 ms
    assert 0.006 < out.time_s < 0.03
    assert out.impact_speed_mps > 0.5
    assert out.release_time_s == pytest.approx(env.physics.timestep())
    assert not env.physics.grasp_active()


def test_hook_passing_within_capture_radius_without_touching_does_not_count(env):
    env.reset()
    axis = np.array([X, 0.0])
    place_hand(env, axis)
    u, n = arm_direction(env)
    a = 0.001  # 1 mm from the axis toward the finger: the finger 1 mm clear of the bar
    closest = math.inf
    for b in np.linspace(-0.008, 0.008, 33):
        place_hand(env, axis + a * u + b * n, 0.02 * n)  # sliding across the bar at 2 cm/s
        ts = env.step(np.zeros(2))
        closest = min(closest, float(np.linalg.norm(ts.observation["hand_to_target"])))
        assert not any(c.bar == "bar_target" for c in env.physics.bar_contacts())
        assert env.task.outcome.status == B.RUNNING
        assert not env.physics.grasp_active()
    assert closest < 0.5 * env.task.capture_radius
    assert env.task.outcome.rejected_touches == ()


def test_fast_impact_does_not_count(env):
    env.reset()
    axis = np.array([X, 0.0])
    place_hand(env, axis)
    u, _ = arm_direction(env)
    # 1.5 mm from the axis toward the finger (the finger 1.5 mm clear of the bar), then the
    # finger drops onto the bar at 1 m/s
    place_hand(env, axis + 0.0015 * u, -1.0 * u)
    for _ in range(5):
        ts = env.step(np.zeros(2))
        if env.task.outcome.rejected_touches:
            break
    touch = env.task.outcome.rejected_touches[0]
    assert touch.reason == "too_fast"
    assert touch.tip_distance_m < env.task.capture_radius
    assert touch.speed_mps > 3.0 * env.task.max_grasp_speed
    assert not env.physics.grasp_active()
    assert env.task.outcome.status == B.RUNNING and not ts.last()


def test_slow_touch_grasps_and_the_equality_holds_for_one_second(env):
    env.reset()
    axis = np.array([X, 0.0])
    place_hand(env, axis)
    u, _ = arm_direction(env)
    place_hand(env, axis + 0.0012 * u, -0.05 * u)  # the same drop at 5 cm/s
    for _ in range(50):
        ts = env.step(np.zeros(2))
        if ts.last():
            break
    out = env.task.outcome
    assert out.status == B.GRASPED and out.bar == "bar_target"
    assert ts.discount == 0.0 and ts.reward == 1.0
    assert out.impact_speed_mps < env.task.max_grasp_speed
    assert out.tip_distance_m < env.task.capture_radius
    assert env.physics.grasp_active()
    # One second more with both motors at full supply (+24 V), pulling the hand off the bar
    # as hard as they can: the equality keeps hook2_tip on the bar's axis.
    physics = env.physics
    state = physics.get_state().copy()

    def worst_distance(settle: int = 25) -> float:
        """Largest hook2_tip distance from the axis over 1 s, after ``settle`` steps in which
        the equality pulls the tip from where it touched onto the axis."""
        worst = 0.0
        for k in range(500):
            physics.set_control(np.full(2, 24.0))
            physics.step()
            if k >= settle:
                worst = max(worst, float(np.linalg.norm(physics.hand_to_target())))
        return worst

    assert worst_distance() < 1e-4  # m: held on the axis within 0.1 mm
    # Without the equality the same drive tears the hook off the bar (it only rests on it).
    physics.set_state(state)
    physics.set_grasp(False)
    assert worst_distance() > 0.1


def test_divergence_ends_the_episode_with_finite_observations(env):
    env.reset()
    env.physics.data.qvel[:] = 1e9  # rad/s: the next step overflows the accelerations
    ts = env.step(np.zeros(2))
    out = env.task.outcome
    assert ts.last() and ts.discount == 0.0
    assert out.status == B.DIVERGED, out
    # dm_control's wording, naming MuJoCo's warning (the accelerations overflow)
    assert out.message == "Physics state is invalid. Warning(s) raised: mjWARN_BADQACC"
    for value in ts.observation.values():
        assert np.all(np.isfinite(value))


def test_reference_policy_grasps_in_the_exact_task(least_effort_path):
    from brachiation_mj.planning.trajectory import Trajectory
    from brachiation_mj.suite import reference

    result = reference.evaluate(Trajectory.load(least_effort_path), episodes=1, task_name="swing_grasp_exact")
    out = result.outcomes[0]
    assert out.status == B.GRASPED, out.message
    assert out.impact_speed_mps < MAX_SPEED and out.tip_distance_m < CAPTURE
    T = Trajectory.load(least_effort_path).T
    assert T - 0.1 < out.time_s <= T + 1e-9  # the hand docks during the last part of the swing


def test_reference_policy_grasps_in_95_of_100_perturbed_episodes(least_effort_path):
    from brachiation_mj.planning.trajectory import Trajectory
    from brachiation_mj.suite import reference

    result = reference.evaluate(Trajectory.load(least_effort_path), episodes=100, seed=0, task_name="swing_grasp")
    assert result.success_rate >= 0.95, result.failures()
    assert all(v < MAX_SPEED for v in result.impact_speeds_mps)


MAX_SPEED = B.MAX_GRASP_SPEED
CAPTURE = B.CAPTURE_RADIUS


# --- another robot: task_kwargs={"params": ...} ----------------------------------------------


def test_the_papers_plant_builds_the_default_model():
    from brachiation_mj.sysid.plant import PAPER_PLANT

    assert B.get_model_and_assets(PAPER_PLANT) == B.get_model_and_assets()


def test_params_builds_that_robot_with_its_two_motors_from_a_plant_or_a_file(tmp_path):
    from brachiation_mj.sysid.params_file import save_params
    from brachiation_mj.sysid.plant import PAPER_PLANT

    plant = PAPER_PLANT.with_values({"m1": 0.55, "I3": 0.004, "R3": 3.0})
    path = save_params(plant, tmp_path / "p.toml")
    u2 = suite.load("brachiation", "swing_grasp").physics.model.actuator("shoulder2_motor").gainprm[0]
    for params in (plant, path, str(path)):
        env = suite.load("brachiation", "swing_grasp", task_kwargs={"random": 0, "params": params})
        m = env.physics.model
        assert m.body("arm1").mass[0] == 0.55
        assert m.body("torso").inertia[1] == 0.004
        assert m.actuator("shoulder1_motor").gainprm[0] == 3.0  # U3
        assert m.actuator("shoulder2_motor").gainprm[0] == u2  # the paper's
        assert env.task.plant == plant


def test_params_delay_reaches_the_motors_that_much_later():
    from brachiation_mj.robot.params import DT
    from brachiation_mj.sysid.plant import PAPER_PLANT

    env = suite.load(
        "brachiation",
        "swing_grasp_exact",
        task_kwargs={"random": 0, "params": PAPER_PLANT.with_values({"delay": 2 * DT})},
    )
    supply = env.physics.model.actuator_ctrlrange[:, 1]
    for _ in range(2):  # the delay line starts afresh each episode
        env.reset()
        ctrl = []
        for k in range(5):
            env.step([0.0, 0.0] if k == 0 else [0.5, -0.5])
            ctrl.append(env.physics.data.ctrl.copy())
        np.testing.assert_array_equal(ctrl[2], [0.0, 0.0])
        np.testing.assert_array_equal(ctrl[3], [0.5 * supply[0], -0.5 * supply[1]])


def test_bad_params_are_refused_naming_them(tmp_path):
    from brachiation_mj.errors import ParameterError
    from brachiation_mj.sysid.params_file import ParamsFileError

    with pytest.raises(ParameterError, match="params must be a Plant, a parameter file's path or a RobotParams"):
        suite.load("brachiation", "swing_grasp", task_kwargs={"params": 42})
    bad = tmp_path / "bad.toml"
    bad.write_text("[robot]\nmass1 = 1\n")
    with pytest.raises(ParamsFileError, match="unknown key robot.mass1"):
        suite.load("brachiation", "swing_grasp", task_kwargs={"params": bad})


def test_attempt_counter_counts_turns_of_the_swing_with_hysteresis():
    c = B.AttemptCounter(0.1)
    for th in (-0.4, -0.2, 0.0, 0.3, 0.25, 0.3, 0.35):  # a dip of 0.05 rad is no turn
        assert not c.update(th)
    assert (c.attempt, c.misses, c.forward) == (1, 0, True)
    assert c.update(0.24)  # 0.11 below the largest value: the swing turned back
    assert (c.attempt, c.misses, c.forward) == (1, 1, False)
    for th in (0.0, -0.3, -0.25):
        assert not c.update(th)
    assert c.attempt == 1  # 0.05 above the least value: still swinging back
    c.update(-0.19)
    assert (c.attempt, c.forward) == (2, True)
    with pytest.raises(ParameterError, match="hysteresis"):
        B.AttemptCounter(0.0)


@pytest.fixture(scope="module")
def swing_hold():
    """A policy holding the shoulders in the retry's swing shape: the body swings back and forth
    under bar_pivot, clear of every bar, and never grasps."""
    from brachiation_mj.control import choice
    from brachiation_mj.control.retry import RetryController
    from brachiation_mj.planning import plan_cache

    rc = RetryController(choice.make("tvlqr", plan_cache.plan("auto").trajectory))
    return lambda physics: rc.hold_voltage(physics.angles(), physics.velocities()) / 24.0


def play_hold(policy, **task_kwargs):
    env = suite.load("brachiation", "swing_grasp_exact", task_kwargs={"random": 0, **task_kwargs})
    ts = env.reset()
    steps = []
    while not ts.last():
        ts = env.step(policy(env.physics))
        steps.append((ts.reward, ts.discount, np.concatenate(list(ts.observation.values()))))
    return env.task.outcome, steps


def test_max_attempts_ends_the_episode_at_the_last_miss(swing_hold):
    one, steps1 = play_hold(swing_hold, time_limit=5.0)
    two, steps2 = play_hold(swing_hold, time_limit=5.0, max_attempts=2)
    three, steps3 = play_hold(swing_hold, time_limit=5.0, max_attempts=3)
    # max_attempts = 1: the misses are counted but the episode runs to the time limit
    assert one.status == B.TIME_LIMIT and one.attempt == 4 and len(steps1) == 2500
    assert (two.status, two.attempt, three.status, three.attempt) == (B.MISSED, 2, B.MISSED, 3)
    assert steps2[-1][1] == 0.0  # terminal
    # one swing period (about 1.2 s for this shape) between the second and the third miss
    assert 1.0 < three.time_s - two.time_s < 1.4
    # the attempt counting does not touch the dynamics: the same steps until the end
    for a, b in zip(steps1, steps3):
        assert a[0] == b[0] and np.array_equal(a[2], b[2])


def test_max_attempts_one_is_the_single_swing_task(swing_hold):
    default, s0 = play_hold(swing_hold)
    one, s1 = play_hold(swing_hold, max_attempts=1)
    assert default == one and len(s0) == len(s1) == 750
    assert all(a[0] == b[0] and a[1] == b[1] and np.array_equal(a[2], b[2]) for a, b in zip(s0, s1))
    env = suite.load("brachiation", "swing_grasp_exact", task_kwargs={"max_attempts": 1})
    assert env.task.max_attempts == 1 and list(env.observation_spec()) == [
        "orientations",
        "velocity",
        "hand_to_target",
        "hand_velocity",
        "time_remaining",
    ]
    for bad in (0, 1.5, True):
        with pytest.raises(ParameterError, match="max_attempts"):
            suite.load("brachiation", "swing_grasp_exact", task_kwargs={"max_attempts": bad})
