"""The suite task against dm_env's conformance tests and what dm_control's suite_test checks."""

from __future__ import annotations

import numpy as np
import pytest
from absl.testing import absltest
from dm_control.rl import control
from dm_env import test_utils

from brachiation_mj import suite
from brachiation_mj.errors import ParameterError, StateError

TASKS = [task for _, task in suite.ALL_TASKS if task.startswith("swing")]  # the ladder's: test_ladder_task.py
_OBJECTS = [
    ("body", "nbody"),
    ("joint", "njnt"),
    ("geom", "ngeom"),
    ("site", "nsite"),
    ("camera", "ncam"),
    ("light", "nlight"),
    ("mesh", "nmesh"),
    ("texture", "ntex"),
    ("material", "nmat"),
    ("equality", "neq"),
    ("tendon", "ntendon"),
    ("actuator", "nu"),
    ("sensor", "nsensor"),
]


def _random_policy(spec, seed):
    rng = np.random.RandomState(seed)
    return lambda ts: rng.uniform(spec.minimum, spec.maximum)


def _trajectory(task, seed, episodes=3, steps=50):
    env = suite.load("brachiation", task, task_kwargs={"random": seed})
    policy = _random_policy(env.action_spec(), seed)
    for _ in range(episodes):
        ts = env.reset()
        yield ts
        for _ in range(steps):
            if ts.last():
                break
            ts = env.step(policy(ts))
            yield ts


class SwingGraspConformance(test_utils.EnvironmentTestMixin, absltest.TestCase):
    def make_object_under_test(self):
        return suite.load("brachiation", "swing_grasp", task_kwargs={"random": 0})


class SwingGraspExactConformance(test_utils.EnvironmentTestMixin, absltest.TestCase):
    def make_object_under_test(self):
        return suite.load("brachiation", "swing_grasp_exact", task_kwargs={"random": 0})


def test_all_tasks():
    assert suite.ALL_TASKS == (
        ("brachiation", "swing_grasp"),
        ("brachiation", "swing_grasp_exact"),
        ("brachiation", "ladder"),
        ("brachiation", "ladder_irregular"),
        ("brachiation", "swing_grasp_rl"),
    )
    assert set(suite.BENCHMARKING) == set(suite.ALL_TASKS[:-1])  # not the training variant


@pytest.mark.parametrize("task", TASKS)
def test_every_model_element_is_named_and_two_cameras(task):
    model = suite.load("brachiation", task).physics.model
    for kind, size in _OBJECTS:
        for i in range(getattr(model, size)):
            assert model.id2name(i, kind) != "", f"unnamed {kind} {i}"
    assert model.ncam >= 2


@pytest.mark.parametrize("task", TASKS)
def test_specs_rewards_discounts(task):
    env = suite.load("brachiation", task)
    spec = env.action_spec()
    assert spec.shape == (2,) and np.all(spec.minimum == -1.0) and np.all(spec.maximum == 1.0)
    assert spec.name.split("\t") == ["shoulder2_motor", "shoulder1_motor"]
    obs_spec = env.observation_spec()
    for ts in _trajectory(task, seed=1):
        assert set(ts.observation) == set(obs_spec)
        for name, value in ts.observation.items():
            assert value.shape == obs_spec[name].shape and value.dtype == obs_spec[name].dtype
            assert np.all(np.isfinite(value))
        if ts.first():
            assert ts.reward is None and ts.discount is None
        else:
            assert isinstance(ts.reward, float) and 0.0 <= ts.reward <= _reward_bound(env, task)
            assert isinstance(ts.discount, float) and 0.0 <= ts.discount <= 1.0


def _reward_bound(env, task: str) -> float:
    """dm_control's rewards lie in [0, 1]; swing_grasp_rl's grasp step pays 1 + the decisions
    left (suite/swing_rl.py), so its bound is 1 + time_limit / its control step."""
    if task != "swing_grasp_rl":
        return 1.0
    from brachiation_mj.suite import swing_rl

    return 1.0 + env.task.time_limit / swing_rl.CONTROL_TIMESTEP


@pytest.mark.parametrize("task", TASKS)
def test_same_seed_same_episode(task):
    for a, b in zip(_trajectory(task, 3), _trajectory(task, 3), strict=True):
        assert a.step_type == b.step_type and a.reward == b.reward and a.discount == b.discount
        for key in a.observation:
            np.testing.assert_array_equal(a.observation[key], b.observation[key])


@pytest.mark.parametrize("task", TASKS)
def test_a_seed_gives_the_same_start_whatever_the_last_episode_left(task):
    """The start's penetration check once saw hand 2 as the last episode left it: open after a
    reset with no steps or an episode that ended before the release, closed on a fresh env or
    after one. Then 93 of 200 seeds started elsewhere (hook2 0.4 mm inside bar_rear was drawn
    again, or not). Now a seed gives one start: ``reseed(s)`` then ``reset()`` is the first
    episode of ``random=s`` after any episode, and a vector env agrees."""
    env = suite.load("brachiation", task)
    hand = env.physics.hand2
    for seed in range(60):
        fresh = suite.load("brachiation", task, task_kwargs={"random": seed}).reset().observation
        for leave_open in (True, False):  # as after a reset with no step / after a release
            if leave_open:
                hand.open()
            else:
                hand.close()
            env.task.reseed(seed)
            start = env.reset().observation
            assert hand.is_open  # the episode starts with the hand just let go, either way
            for key in fresh:
                np.testing.assert_array_equal(start[key], fresh[key], err_msg=f"seed {seed}, {key}")
    # the vector env's envs start as the task does, twice with one seed
    from brachiation_mj.suite import batched

    envs = batched.make(task, num_envs=4, seed=0)
    try:
        a, _ = envs.reset(seed=3)
        b, _ = envs.reset(seed=3)
        np.testing.assert_array_equal(a, b)
    finally:
        envs.close()


@pytest.mark.parametrize("task", TASKS)
def test_flat_observation(task):
    env = suite.load("brachiation", task, environment_kwargs={"flat_observation": True})
    assert set(env.observation_spec()) == {control.FLAT_OBSERVATION_KEY}
    ts = env.step(np.zeros(2))
    assert ts.observation[control.FLAT_OBSERVATION_KEY].shape == (6 + 3 + 2 + 2 + 1,)


@pytest.mark.parametrize("task", TASKS)
def test_observations_do_not_share_memory_and_none_stays_constant(task):
    env = suite.load("brachiation", task)
    first = env.reset()
    second = env.step(np.zeros(2))
    for name, value in first.observation.items():
        assert not np.may_share_memory(value, second.observation[name]), name
    stacked = {}
    for ts in _trajectory(task, seed=0, episodes=2, steps=300):
        for name, value in ts.observation.items():
            stacked.setdefault(name, []).append(value)
    for name, values in stacked.items():
        values = np.array(values)
        assert not np.any(np.all(values == values[0], axis=0)), f"{name} has a constant element"


def test_reset_randomizes_perturbed_task_only():
    env = suite.load("brachiation", "swing_grasp", task_kwargs={"random": 42})
    q1 = env.reset().observation["orientations"]
    q2 = env.reset().observation["orientations"]
    assert not np.array_equal(q1, q2)
    angles = np.arctan2(q2[:3], q2[3:])
    deviation = np.rad2deg(angles - np.deg2rad([-25.0, -155.0, 25.0]))
    assert np.all(np.abs(deviation) <= 1.0 + 1e-9) and np.any(np.abs(deviation) > 0.05)
    exact = suite.load("brachiation", "swing_grasp_exact", task_kwargs={"random": 42})
    e1, e2 = exact.reset().observation, exact.reset().observation
    for key in e1:
        np.testing.assert_array_equal(e1[key], e2[key])


def test_control_timestep_and_time_limit():
    env = suite.load("brachiation", "swing_grasp_exact")
    assert env.control_timestep() == pytest.approx(0.002)
    env5 = suite.load("brachiation", "swing_grasp_exact", environment_kwargs={"control_timestep": 0.01})
    assert env5.control_timestep() == pytest.approx(0.01)
    ts = env.reset()
    n = 0
    while not ts.last():
        ts = env.step(np.zeros(2))  # 0 V: the motors brake, hook2 stays on bar_rear
        n += 1
    assert n == 750 and ts.discount == 1.0
    assert env.task.outcome.status == "time_limit" and not env.task.outcome.grasped


def test_actions_are_clipped_and_bad_actions_raise():
    env = suite.load("brachiation", "swing_grasp_exact")
    env.reset()
    env.step(np.array([3.0, -7.0]))
    np.testing.assert_array_equal(env.physics.data.ctrl, [24.0, -24.0])
    with pytest.raises(StateError, match="shape"):
        env.step(np.zeros(3))
    with pytest.raises(StateError, match="finite"):
        env.step(np.array([np.nan, 0.0]))


def test_bad_names_and_kwargs_raise():
    with pytest.raises(ParameterError, match="swing_grasp, swing_grasp_exact, ladder, ladder_irregular"):
        suite.load("brachiation", "swing")
    with pytest.raises(ParameterError, match="brachiation"):
        suite.load("acrobot", "swingup")
    with pytest.raises(ParameterError, match="capture_radiuss"):
        suite.load("brachiation", "swing_grasp", task_kwargs={"capture_radiuss": 0.01})
    with pytest.raises(ParameterError, match="capture_radius"):
        suite.load("brachiation", "swing_grasp", task_kwargs={"capture_radius": -0.01})
    with pytest.raises(ParameterError, match="angle_noise"):
        suite.load("brachiation", "swing_grasp", task_kwargs={"angle_noise": float("nan")})
    for task in ("swing_grasp", "swing_grasp_rl", "ladder"):  # a seed, or numpy's own error
        with pytest.raises(ParameterError, match="random must be an integer, got 1.5"):
            suite.load("brachiation", task, task_kwargs={"random": 1.5})
        with pytest.raises(ParameterError, match="random must be >= 0, got -1"):
            suite.load("brachiation", task, task_kwargs={"random": -1})
        with pytest.raises(ParameterError, match="n_sub_steps must be >= 1, got 0"):  # not ZeroDivisionError
            suite.load("brachiation", task, environment_kwargs={"n_sub_steps": 0})
        with pytest.raises(ParameterError, match="control_timestep must be > 0, got -0.01"):
            suite.load("brachiation", task, environment_kwargs={"control_timestep": -0.01})
    # a RandomState is taken as dm_control takes it: the same starts as the seed it was made from
    first = [
        suite.load("brachiation", "swing_grasp", task_kwargs={"random": r}).reset().observation
        for r in (np.random.RandomState(3), 3)
    ]
    for key in first[1]:
        np.testing.assert_array_equal(first[0][key], first[1][key])


def test_visualize_reward_tints_link2():
    """Link 2's colour moves toward yellow (1, 0.85, 0.1) by reward ** 4 after each step."""
    env = suite.load("brachiation", "swing_grasp_exact", visualize_reward=True)
    red = np.array(env.physics.named.model.mat_rgba["arm2_mat"])
    yellow = np.array([1.0, 0.85, 0.1, 1.0])

    def assert_tinted(reward: float) -> None:
        tint = reward**4
        np.testing.assert_allclose(
            env.physics.named.model.mat_rgba["arm2_mat"], tint * yellow + (1 - tint) * red, rtol=0, atol=1e-7
        )

    env.reset()
    ts = env.step(np.zeros(2))
    # hook2 starts on bar_rear, two bar spacings (0.499 m) from bar_target: far's Gaussian 0.1
    assert ts.reward == pytest.approx(0.1, abs=1e-4)
    assert_tinted(ts.reward)
    for _ in range(100):  # full supply swings hook2 toward bar_target: the reward doubles
        ts = env.step(np.ones(2))
    assert ts.reward == pytest.approx(0.19995, abs=1e-4)
    assert_tinted(ts.reward)
