"""The ladder tasks (suite/ladder_task.py): dm_env conformance, suite_test properties, the irregular
ladder's geometry per reset, the start, the gait as a policy in the task, bad input."""

from __future__ import annotations

import numpy as np
import pytest
from absl.testing import absltest
from dm_env import test_utils

from brachiation_mj import suite
from brachiation_mj.errors import ParameterError, StateError
from brachiation_mj.mjcf import free
from brachiation_mj.mjcf import ladder_model as lm
from brachiation_mj.mjcf.conventions import to_paper
from brachiation_mj.mjcf.ladder import bar_positions
from brachiation_mj.robot.params import INITIAL_POSTURE, bar_spacing
from brachiation_mj.sim import gait, swing_plans, swing_tracker
from brachiation_mj.sim import traversal as tv
from brachiation_mj.suite import ladder_task as L

TASKS = ["ladder", "ladder_irregular"]
X0 = bar_spacing()
OBS = {
    "orientations": 6,
    "velocity": 3,
    "root_position": 2,
    "root_velocity": 2,
    "holding": 2,
    "held_bars": 2,
    "hand_to_next_bar": 2,
    "hand_velocity": 2,
    "next_gap": 2,
    "bars_reached": 1,
    "time_remaining": 1,
}


class LadderConformance(test_utils.EnvironmentTestMixin, absltest.TestCase):
    def make_object_under_test(self):
        return suite.load("brachiation", "ladder", task_kwargs={"random": 0})


class LadderIrregularConformance(test_utils.EnvironmentTestMixin, absltest.TestCase):
    def make_object_under_test(self):
        return suite.load("brachiation", "ladder_irregular", task_kwargs={"random": 0})


def _trajectory(task, seed, episodes=2, steps=60):
    env = suite.load("brachiation", task, task_kwargs={"random": seed})
    rng = np.random.RandomState(seed)
    for _ in range(episodes):
        ts = env.reset()
        yield ts
        for _ in range(steps):
            if ts.last():
                break
            ts = env.step(rng.uniform(-1.0, 1.0, 2))
            yield ts


@pytest.mark.parametrize("task", TASKS)
def test_specs_rewards_discounts_and_names(task):
    env = suite.load("brachiation", task)
    spec = env.action_spec()
    assert spec.shape == (2,) and spec.name.split("\t") == ["shoulder2_motor", "shoulder1_motor"]
    obs_spec = env.observation_spec()
    assert {k: v.shape for k, v in obs_spec.items()} == {k: (n,) for k, n in OBS.items()}
    for ts in _trajectory(task, 1):
        for name, value in ts.observation.items():
            assert value.shape == obs_spec[name].shape and value.dtype == obs_spec[name].dtype
            assert np.all(np.isfinite(value))
        if not ts.first():
            assert isinstance(ts.reward, float) and 0.0 <= ts.reward <= L.SHAPING_WEIGHT
            assert ts.discount == 1.0
    model = env.physics.model
    for kind, size in (
        ("body", "nbody"),
        ("joint", "njnt"),
        ("geom", "ngeom"),
        ("site", "nsite"),
        ("equality", "neq"),
        ("tendon", "ntendon"),
        ("actuator", "nu"),
    ):
        for i in range(getattr(model, size)):
            assert model.id2name(i, kind) != "", f"unnamed {kind} {i}"
    assert model.neq == 2 * lm.LADDER_BARS and model.ncam >= 2
    assert env.task.time_limit == pytest.approx(20 * 1.2)


@pytest.mark.parametrize("task", TASKS)
def test_same_seed_same_episode(task):
    for a, b in zip(_trajectory(task, 3), _trajectory(task, 3), strict=True):
        assert a.step_type == b.step_type and a.reward == b.reward
        for key in a.observation:
            np.testing.assert_array_equal(a.observation[key], b.observation[key])


@pytest.mark.parametrize("task", TASKS)
def test_a_seed_gives_the_same_start_whatever_hands_the_last_episode_left_open(task):
    """The start's penetration check sees both hands closed, whatever the last episode left
    (a holding hand is open): one seed, one start, as a fresh env's first episode."""
    env = suite.load("brachiation", task)
    env.reset()
    hands = env.task._trav.hands
    for seed in range(20):
        fresh = suite.load("brachiation", task, task_kwargs={"random": seed}).reset().observation
        for opened in ((), (1,), (2,), (1, 2)):
            for h, hand in hands.items():
                hand.open() if h in opened else hand.close()
            env.task._random = np.random.RandomState(seed)  # dm_control's Task keeps its draws there
            start = env.reset().observation
            for key in fresh:
                np.testing.assert_array_equal(start[key], fresh[key], err_msg=f"seed {seed}, open {opened}, {key}")


def test_start_is_the_swing_tasks():
    """Same seed, same start noise as swing_grasp: the same angles and velocities."""
    swing = suite.load("brachiation", "swing_grasp", task_kwargs={"random": 7}).reset().observation
    lad = suite.load("brachiation", "ladder", task_kwargs={"random": 7}).reset().observation
    np.testing.assert_allclose(lad["orientations"], swing["orientations"], atol=1e-15)
    np.testing.assert_allclose(lad["velocity"], swing["velocity"], atol=1e-15)
    np.testing.assert_array_equal(lad["holding"], [1.0, 0.0])
    np.testing.assert_array_equal(lad["held_bars"], [1.0, -1.0])
    np.testing.assert_allclose(lad["next_gap"], [X0, 0.0], atol=1e-12)
    np.testing.assert_allclose(lad["root_position"], [0.0, 0.0], atol=0)


def test_irregular_ladder_per_reset_and_restored_exactly():
    env = suite.load("brachiation", "ladder_irregular", task_kwargs={"random": 5})
    m = env.physics.model.ptr
    compiled = (m.body_pos.copy(), m.geom_pos.copy(), m.geom_quat.copy(), m.geom_size.copy())
    ladders = []
    for _ in range(3):
        obs = env.reset().observation
        lad = env.task.ladder
        ladders.append(lad)
        gaps = np.array(lad.spacings_m)
        heights = np.array(lad.heights_m)
        assert np.all((gaps >= 0.85 * X0) & (gaps <= 1.15 * X0)) and np.ptp(gaps) > 0.1 * X0
        assert np.all(np.abs(heights) <= 0.02) and heights[1] == 0.0 and np.ptp(heights) > 0.01
        xz = np.array([m.body_pos[m.body(lm.bar_name(i)).id, ::2] for i in range(lm.LADDER_BARS)])
        np.testing.assert_allclose(xz, bar_positions(lad), atol=1e-15)
        np.testing.assert_allclose(obs["next_gap"], [gaps[1], heights[2]], atol=1e-15)
        d = env.physics.data.ptr
        np.testing.assert_allclose(d.site("bar_07_axis").xpos[::2], xz[7], atol=1e-15)
        # hand 1 on bar 1, hand 2 within the start noise of bar 0 (the hanging posture for its gap)
        assert np.linalg.norm(d.site("hook2_tip").xpos[::2] - xz[0]) < 0.02
    assert ladders[0] != ladders[1]
    # the rails follow the bars: each rail's ends are its bars' ends (visual only)
    for i in (0, 10):
        g = m.geom(f"rail_left_{i:02d}").id
        half = m.geom_size[g, 1]
        ends = [
            env.physics.data.ptr.geom_xpos[g] + s * half * env.physics.data.ptr.geom_xmat[g].reshape(3, 3)[:, 2]
            for s in (-1, 1)
        ]
        np.testing.assert_allclose(sorted(e[0] for e in ends), xz[[i, i + 1], 0], atol=1e-12)
    # the regular positions, put back by the same mover, are the compiled model's
    mover = lm.BarMover(m, lm.LADDER_BARS)
    mover.apply(lm.ladder_geometry(lm.LADDER_BARS))
    for now, then in zip((m.body_pos, m.geom_pos, m.geom_quat, m.geom_size), compiled):
        np.testing.assert_allclose(now, then, atol=1e-12)
    # and the same seed draws the same ladders
    env2 = suite.load("brachiation", "ladder_irregular", task_kwargs={"random": 5})
    env2.reset()
    assert env2.task.ladder == ladders[0]


class GaitPolicy:
    """The gait's tracking as a policy of the task: supply fractions from sim.swing_tracker.SwingTracker
    (its swing tracking, and its body hold while both hands hold)."""

    def __init__(self, env):
        self.env = env

    def __call__(self, ts):
        trav = self.env.task.traversal
        phys = self.env.physics
        rec = trav.swing.record
        plan = swing_plans.plan_swing(rec.hand)
        tracker = swing_tracker.SwingTracker(plan)
        d = phys.data.ptr
        hinges = list(free.HINGE_DOFS)
        q, qd = to_paper(d.qpos[hinges]), to_paper(d.qvel[hinges])
        if trav.phase == tv.DWELL:  # both hands hold: the gait's body hold, as run_gait drives it
            return np.array(tracker.hold_voltage(*tracker.view_state(tuple(q), tuple(qd)))) / 24.0
        v = tracker.voltage(d.time - rec.start_time_s, q, qd)
        return v / 24.0


def test_the_gait_as_a_policy_brachiates_the_task(gait_plans):
    """A 4-bar ladder task driven by the gait's tracking: both swings caught, one reward of 1
    per new bar, success (discount 0), the outcome listing every swing as run_gait does."""
    env = suite.load("brachiation", "ladder", task_kwargs={"random": 2, "bars": 4})
    policy = GaitPolicy(env)
    ts = env.reset()
    rewards = []
    while not ts.last():
        ts = env.step(policy(ts))
        rewards.append(ts.reward)
    out = env.task.outcome
    assert out.status == tv.REACHED_END and out.bars_reached == 2 and ts.discount == 0.0
    assert sum(r == 1.0 for r in rewards) == 2 and max(r for r in rewards if r < 1.0) <= L.SHAPING_WEIGHT
    ref = gait.run_gait(4, seed=2).outcome
    for a, b in zip(out.swings, ref.swings, strict=True):
        assert (a.hand, a.from_bar, a.to_bar, a.status) == (b.hand, b.from_bar, b.to_bar, "grasped")
        assert a.grasp_time_s == pytest.approx(b.grasp_time_s, abs=1e-9)
        assert a.impact_speed_mps == pytest.approx(b.impact_speed_mps, abs=1e-9)
        assert a.energy_j == pytest.approx(b.energy_j, rel=1e-9)


def test_zero_volts_runs_to_the_time_limit():
    env = suite.load("brachiation", "ladder", task_kwargs={"random": 0, "bars": 3, "time_limit": 0.3})
    ts = env.reset()
    n = 0
    while not ts.last():
        ts = env.step(np.zeros(2))
        n += 1
    assert n == 150 and ts.discount == 1.0 and env.task.outcome.status == tv.TIME_LIMIT


def test_bad_input():
    with pytest.raises(ParameterError, match="bars"):
        suite.load("brachiation", "ladder", task_kwargs={"bars": 2})
    with pytest.raises(ParameterError, match="dwell_s"):
        suite.load("brachiation", "ladder", task_kwargs={"dwell_s": float("nan")})
    env = suite.load("brachiation", "ladder")
    env.reset()
    with pytest.raises(StateError, match="shape"):
        env.step(np.zeros(3))
    with pytest.raises(StateError, match="finite"):
        env.step(np.array([np.nan, 0.0]))


def test_start_posture_is_the_papers_on_the_regular_ladder():
    np.testing.assert_array_equal(tv.start_posture(lm.ladder_geometry(22)), INITIAL_POSTURE)


def test_params_builds_the_ladder_of_that_robot_and_delays_its_motors():
    from brachiation_mj.robot.params import DT
    from brachiation_mj.sysid.plant import PAPER_PLANT

    default = suite.load("brachiation", "ladder", task_kwargs={"random": 0, "bars": 4})
    paper = suite.load("brachiation", "ladder", task_kwargs={"random": 0, "bars": 4, "params": PAPER_PLANT})
    for name in ("body_mass", "body_inertia", "actuator_gainprm", "dof_damping", "geom_size"):
        np.testing.assert_array_equal(getattr(paper.physics.model, name), getattr(default.physics.model, name))
    plant = PAPER_PLANT.with_values({"m3": 0.9, "R3": 3.0, "delay": DT})
    env = suite.load("brachiation", "ladder", task_kwargs={"random": 0, "bars": 4, "params": plant})
    m = env.physics.model
    assert m.body("torso").mass[0] == 0.9
    assert m.actuator("shoulder1_motor").gainprm[0] == 3.0
    assert m.actuator("shoulder2_motor").gainprm[0] == default.physics.model.actuator("shoulder2_motor").gainprm[0]
    env.reset()
    env.step([0.0, 0.0])
    env.step([0.5, 0.5])
    np.testing.assert_array_equal(env.physics.data.ctrl, [0.0, 0.0])  # one step late
    env.step([0.5, 0.5])
    np.testing.assert_array_equal(env.physics.data.ctrl, 0.5 * m.actuator_ctrlrange[:, 1])
