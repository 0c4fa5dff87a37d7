"""swing_grasp_rl (suite/swing_rl.py), batched, and scripts/train_rl.py (SB3 adapter, training)."""

from __future__ import annotations

import csv
import importlib.util
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from absl.testing import absltest
from dm_env import test_utils

from brachiation_mj import suite
from brachiation_mj.suite import swing_rl
from brachiation_mj.suite.swing_rl import CONTROL_TIMESTEP, NEAR_MARGIN, SUB_STEPS, shaped_reward

_SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "train_rl.py"


class SwingGraspRLConformance(test_utils.EnvironmentTestMixin, absltest.TestCase):
    def make_object_under_test(self):
        return suite.load("brachiation", "swing_grasp_rl", task_kwargs={"random": 0})


def test_control_step_and_episode_length():
    env = suite.load("brachiation", "swing_grasp_rl", task_kwargs={"random": 0})
    assert env.control_timestep() == pytest.approx(0.010) and SUB_STEPS == 5
    ts, n = env.reset(), 0
    while not ts.last():
        ts = env.step(np.zeros(2))  # 0 V: the motors brake, hook2 stays near bar_rear
        n += 1
    assert n == 150 and ts.discount == 1.0 and env.task.outcome.status == "time_limit"


def test_shaped_reward_values():
    margin = 2 * 0.5  # reward_margin_m as passed (m)
    # at the axis, at rest: far = near = slow = 1
    assert shaped_reward(0.0, 0.0, False, 1.0, reward_margin_m=margin) == pytest.approx(1.0)
    # at NEAR_MARGIN, slow: near = 0.1
    far = math.exp(-0.5 * (NEAR_MARGIN / margin) ** 2 * (-2 * math.log(0.1)))
    assert shaped_reward(NEAR_MARGIN, 0.1, False, 1.0, reward_margin_m=margin) == pytest.approx(
        0.5 * far + 0.05, rel=1e-12)
    # at the axis, 1 m/s above the grasp speed: slow = 0.1
    assert shaped_reward(0.0, 1.2, False, 1.0, reward_margin_m=margin) == pytest.approx(0.55)
    # a grasp with 0.85 s left pays 1 + 85 steps: more than hovering (<= 1 per step) could
    assert shaped_reward(0.01, 0.1, True, 0.85, reward_margin_m=margin) == pytest.approx(86.0)
    assert CONTROL_TIMESTEP == pytest.approx(0.010)


def test_same_dynamics_and_outcomes_as_swing_grasp_with_held_actions():
    # swing_grasp_rl's step is 5 of swing_grasp's with the action held, the detection after
    # each physics step: states and outcomes (status and time) are bit-identical
    statuses, times = [], []
    for seed, base in ((0, [1.0, 1.0]), (1, [1.0, -1.0]), (2, [-1.0, 1.0])):
        fine = suite.load("brachiation", "swing_grasp", task_kwargs={"random": seed})
        coarse = suite.load("brachiation", "swing_grasp_rl", task_kwargs={"random": seed})
        rng = np.random.default_rng(seed)
        a_ts, b_ts = fine.reset(), coarse.reset()
        while not b_ts.last():
            action = np.clip(np.array(base) + rng.uniform(-0.3, 0.3, 2), -1, 1)
            for _ in range(SUB_STEPS):
                if not a_ts.last():
                    a_ts = fine.step(action)
            b_ts = coarse.step(action)
            if not fine.task.outcome.done:
                np.testing.assert_array_equal(fine.physics.angles(), coarse.physics.angles())
                np.testing.assert_array_equal(fine.physics.velocities(),
                                              coarse.physics.velocities())
        assert a_ts.last() and b_ts.discount == a_ts.discount
        assert coarse.task.outcome.status == fine.task.outcome.status
        assert coarse.task.outcome.time_s == fine.task.outcome.time_s
        statuses.append(fine.task.outcome.status)
        times.append(fine.task.outcome.time_s)
    # full supply swings a link into a bar: failures detected between two decisions (2 ms)
    assert set(statuses) <= {"wrong_bar", "other_part_on_bar"}, statuses
    assert any(abs(t / CONTROL_TIMESTEP - round(t / CONTROL_TIMESTEP)) > 0.1 for t in times), times


def test_batched_equals_dm_control_task():
    from brachiation_mj.suite import batched

    B = 4
    vec = batched.make("swing_grasp_rl", num_envs=B, seed=7)
    envs = [suite.load("brachiation", "swing_grasp_rl", task_kwargs={"random": 7 + i})
            for i in range(B)]
    obs, _ = vec.reset()
    last = [env.reset() for env in envs]
    rng = np.random.default_rng(0)
    ends = 0
    for _ in range(400):
        actions = rng.uniform(-1, 1, (B, 2))
        obs, rewards, terminated, truncated, _ = vec.step(actions)
        for i, env in enumerate(envs):
            if last[i].last():  # the vector env's next-step autoreset
                last[i] = env.reset()
                assert rewards[i] == 0.0
            else:
                last[i] = env.step(actions[i])
                assert rewards[i] == pytest.approx(last[i].reward, rel=1e-12, abs=1e-15)
                assert last[i].last() == bool(terminated[i] or truncated[i])
                ends += last[i].last()
            np.testing.assert_allclose(obs[i, :6], np.float32(
                last[i].observation["orientations"]), rtol=0, atol=0)
    assert ends >= 8


# ---------------------------------------------------------------- the training script
@pytest.fixture(scope="module")
def train_rl():
    pytest.importorskip("stable_baselines3", reason="stable-baselines3 not installed (extra 'rl')")
    spec = importlib.util.spec_from_file_location("train_rl", _SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules["train_rl"] = module  # its dataclass looks its module up there
    spec.loader.exec_module(module)
    return module


def test_adapter_follows_sb3_vecenv_contract(train_rl):
    from brachiation_mj.suite import batched

    B = 3
    venv = train_rl.SB3VecEnv(batched.make("swing_grasp_rl", num_envs=B, seed=0, time_limit=0.05))
    obs = venv.reset()
    assert obs.shape == (B, 14) and obs.dtype == np.float32
    np.testing.assert_allclose(obs[:, 13], 0.05)  # time remaining (s)
    for step in range(1, 6):
        venv.step_async(np.zeros((B, 2), dtype=np.float32))
        obs, rewards, dones, infos = venv.step_wait()
        assert rewards.shape == (B,) and dones.shape == (B,) and len(infos) == B
        assert dones.dtype == bool
    # 5 steps of 10 ms: the 0.05 s limit, every env truncated and reset in the same step
    assert dones.all()
    for info, o in zip(infos, obs):
        assert info["TimeLimit.truncated"] and not info["is_success"]
        assert info["terminal_observation"][13] == pytest.approx(0.0, abs=1e-6)
        assert info["episode"]["l"] == 5 and info["status"] == "time_limit"
        assert o[13] == pytest.approx(0.05)  # the next episode's first observation
    assert len(venv.episodes) == B
    venv.step_async(np.zeros((B, 2)))
    obs, _, dones, infos = venv.step_wait()
    assert not dones.any() and obs[0, 13] == pytest.approx(0.04, abs=1e-6)
    assert venv.get_attr("num_envs") == [B] * B and venv.env_is_wrapped(object) == [False] * B
    # seeding: the same seed gives the same starts
    venv.seed(11)
    first = venv.reset()
    venv.seed(11)
    np.testing.assert_array_equal(venv.reset(), first)
    venv.close()


def test_tiny_training_run_writes_curve_policy_and_evaluation(train_rl, tmp_path):
    out = tmp_path / "run"
    code = train_rl.main(["--steps", "2048", "--num-envs", "8", "--n-steps", "64",
                          "--batch-size", "256", "--log-every", "256", "--eval-episodes", "4",
                          "--out", str(out)])
    assert code == 0
    for name in ("curve.csv", "curve.png", "policy.zip", "vecnormalize.pkl",
                 "evaluation.json", "config.json"):
        assert (out / name).stat().st_size > 0, name
    assert not list(out.glob(".*.tmp"))  # no temporary file left
    rows = list(csv.DictReader(open(out / "curve.csv")))
    steps = [int(r["steps"]) for r in rows]
    assert steps == sorted(set(steps)) and steps[-1] <= 2048  # rows where episodes ended
    # 256 steps per env: each of the 8 envs ended at least one 150-step episode
    assert sum(int(r["episodes"]) for r in rows) >= 8
    assert all(0.0 <= float(r["success_rate"]) <= 1.0 for r in rows)
    evaluation = json.loads((out / "evaluation.json").read_text())
    assert evaluation["episodes"] == 4 and len(evaluation["episodes_detail"]) == 4
    assert [e["seed"] for e in evaluation["episodes_detail"]] == [10**6 + k for k in range(4)]
    statuses = [e["status"] for e in evaluation["episodes_detail"]]
    assert evaluation["success_rate"] == statuses.count("grasped") / 4
    assert sum(evaluation["failures"].values()) == 4 - statuses.count("grasped")
    config = json.loads((out / "config.json").read_text())
    assert config["steps_trained"] == 2048 and config["hyperparameters"]["num_envs"] == 8
    from stable_baselines3 import PPO

    model = PPO.load(out / "policy.zip", device="cpu")
    action, _ = model.predict(np.zeros(14, dtype=np.float32), deterministic=True)
    assert action.shape == (2,)


def test_bad_arguments_exit_with_a_message(train_rl, capsys):
    with pytest.raises(SystemExit):
        train_rl.main(["--minutes", "-1"])
    assert "--minutes must be a positive number, got -1" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        train_rl.main(["--task", "swing"])


def test_variant_registered():
    assert ("brachiation", "swing_grasp_rl") in suite.ALL_TASKS
    assert swing_rl.swing_grasp_rl is suite.SUITE["swing_grasp_rl"]


# ---------------------------------------------------------------- potential-based shaping
def test_potential_shaping_telescopes_and_keeps_the_grasp(train_rl):
    """r' = r_grasp + gamma Phi(s') - Phi(s): the discounted sum over an episode is
    gamma^T Phi(s_T) - Phi(s_0) (+ the discounted grasp reward); Phi = 0 after a termination."""
    rng = np.random.default_rng(3)
    gamma, T = 0.99, 40
    obs = rng.normal(0.0, 0.2, (T + 1, 14))
    phi = train_rl.potential(obs, 10.0)
    assert phi.shape == (T + 1,) and (phi > 0).all() and (phi <= 10.0).all()
    none = np.zeros(T, dtype=bool)
    task_rewards = rng.uniform(0, 1, T)  # the task's per-step terms are dropped
    r = train_rl.shaped_rewards(task_rewards, none, none, phi[:-1], phi[1:], gamma)
    discounted = float(np.sum(gamma ** np.arange(T) * r))
    assert discounted == pytest.approx(gamma ** T * phi[-1] - phi[0], abs=1e-12)
    # a grasp at the last step: its reward stays, the absorbing state's potential is 0
    grasp = none.copy()
    grasp[-1] = True
    r = train_rl.shaped_rewards(np.full(T, 86.0), grasp, grasp, phi[:-1], phi[1:], gamma)
    assert r[-1] == pytest.approx(86.0 - phi[-2], abs=1e-12)
    np.testing.assert_allclose(r[:-1], gamma * phi[1:-1] - phi[:-2], atol=1e-12)
    # Phi is swing_grasp_rl's step reward (scaled): 10 at the axis at rest
    at_bar = np.zeros((1, 14))
    assert train_rl.potential(at_bar, 10.0)[0] == pytest.approx(10.0)


def test_potential_shaping_wrapper_on_the_adapter(train_rl):
    from brachiation_mj.suite import batched

    B, gamma = 3, 0.99
    venv = train_rl.SB3VecEnv(batched.make("swing_grasp_rl", num_envs=B, seed=0, time_limit=0.05))
    shaped = train_rl.PotentialShaping(venv, gamma, 10.0)
    obs = shaped.reset()
    for _ in range(5):
        shaped.step_async(np.zeros((B, 2), dtype=np.float32))
        nxt, rewards, dones, infos = shaped.step_wait()
        last = np.array([i["terminal_observation"] if d else o for i, d, o in zip(infos, dones, nxt)])
        expected = gamma * train_rl.potential(last, 10.0) - train_rl.potential(obs, 10.0)
        np.testing.assert_allclose(rewards, expected, rtol=1e-6, atol=1e-6)
        obs = nxt
    assert dones.all()  # the 0.05 s limit: truncated, s' the last observation (bootstrapped)


def test_tolerance_curriculum_moves_to_the_tasks_limits(train_rl):
    from brachiation_mj.suite import batched

    venv = train_rl.SB3VecEnv(batched.make("swing_grasp_rl", num_envs=2, seed=0))
    cur = train_rl.ToleranceCurriculum(venv, window=4, promote=0.5, levels=2)
    assert (venv.env.capture_radius_m, venv.env.max_grasp_speed_mps) == (0.02, 1.0)
    venv.episodes.extend([(0.0, 1, "grasped")] * 2 + [(0.0, 1, "time_limit")] * 2)
    cur._on_step()
    assert cur.level == 1
    assert venv.env.capture_radius_m == pytest.approx(math.sqrt(0.02 * 0.005))
    venv.episodes.extend([(0.0, 1, "time_limit")] * 4)
    cur._on_step()
    assert cur.level == 1  # 0 of the last 4 grasped
    venv.episodes.extend([(0.0, 1, "grasped")] * 4)
    cur._on_step()
    assert cur.level == 2
    assert venv.env.capture_radius_m == pytest.approx(0.005)
    assert venv.env.max_grasp_speed_mps == pytest.approx(0.2)


def test_tolerance_curriculum_reaches_the_randomized_envs_tasks(train_rl):
    """With --randomize (SuiteVectorEnv, dm_control tasks stepped in Python) the curriculum's
    levels reach every task's grasp test, not only an attribute of the adapter."""
    venv = train_rl.SB3VecEnv(train_rl.SuiteVectorEnv("swing_grasp_rl", 2, 0, randomize="realistic"))
    cur = train_rl.ToleranceCurriculum(venv, window=4, promote=0.5, levels=2)
    tests = [(env.task.capture_radius, env.task.max_grasp_speed) for env in venv.env.envs]
    assert tests == [(0.02, 1.0)] * 2 and cur.final == (0.005, 0.2)
    venv.episodes.extend([(0.0, 1, "grasped")] * 4)
    cur._on_step()
    radius = math.sqrt(0.02 * 0.005)
    assert [env.task.capture_radius for env in venv.env.envs] == [pytest.approx(radius)] * 2
    assert [env.task.max_grasp_speed for env in venv.env.envs] == [pytest.approx(math.sqrt(1.0 * 0.2))] * 2
    from brachiation_mj.errors import ParameterError

    with pytest.raises(ParameterError, match="capture_radius must be > 0, got -1"):
        venv.env.capture_radius_m = -1


# ---------------------------------------------------------------- randomized training
def test_suite_vector_env_equals_the_batched_env(train_rl):
    from brachiation_mj.suite import batched

    B = 3
    a = batched.make("swing_grasp_rl", num_envs=B, seed=5, time_limit=0.2)
    b = train_rl.SuiteVectorEnv("swing_grasp_rl", B, 5, time_limit=0.2)
    oa, _ = a.reset()
    ob, _ = b.reset()
    np.testing.assert_array_equal(oa, ob)
    rng = np.random.default_rng(1)
    for _ in range(20):
        act = rng.uniform(-1, 1, (B, 2))
        oa, ra, ta, ua, ia = a.step(act)
        ob, rb, tb, ub, ib = b.step(act)
        np.testing.assert_array_equal(oa, ob)
        np.testing.assert_allclose(ra, rb, rtol=1e-12, atol=1e-15)
        np.testing.assert_array_equal(ta | ua, tb | ub)
        np.testing.assert_array_equal(ia["status"], ib["status"])
        if (ta | ua).any():
            mask = ta | ua
            oa[mask] = a.reset(options={"reset_mask": mask})[0][mask]
            ob = b.reset(options={"reset_mask": mask})[0]
            np.testing.assert_array_equal(oa, ob)


def test_swing_grasp_rl_randomized_is_seeded_and_sensed():
    def episode(seed):
        env = suite.load("brachiation", "swing_grasp_rl",
                         task_kwargs={"random": seed, "randomize": "realistic"})
        ts = env.reset()
        obs = [ts.observation["orientations"].copy()]
        for _ in range(5):
            ts = env.step(np.array([0.3, -0.2]))
            obs.append(ts.observation["orientations"].copy())
        return env, np.array(obs)

    env, first = episode(4)
    _, again = episode(4)
    np.testing.assert_array_equal(first, again)
    from brachiation_mj.sim import scenario

    assert env.task.draw is not None and env.task.randomize is scenario.REALISTIC
    # encoder counts: angles read in steps of 2 pi / 2000 (orientations from read angles)
    q = np.arctan2(first[:, :3], first[:, 3:])
    counts = q / (2 * np.pi / env.task.randomize.encoder)
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)
    assert env.control_timestep() == pytest.approx(0.010)
    from brachiation_mj.suite import batched
    from brachiation_mj.errors import ParameterError

    with pytest.raises(ParameterError, match="randomize"):
        batched.make("swing_grasp_rl", num_envs=1, seed=0, randomize="realistic")


def test_reference_evaluation_reads_the_observation(train_rl, least_effort):
    """evaluate_reference: the planned swing tracked from the observations on the evaluation
    seeds; nominal swing_grasp_rl (10 ms): the TVLQR grasps, each grasp within the task's limits."""
    result = train_rl.evaluate_reference(least_effort.trajectory, "swing_grasp_rl", 2, "tvlqr")
    assert result["statuses"] == ["grasped", "grasped"] and result["success_rate"] == 1.0
    assert all(0.5 < t < 0.75 for t in result["grasp_time_s"])  # the plan's T is 0.646 s
    assert all(v <= 0.2 for v in result["impact_speed_mps"])
    assert result["seeds"] == "RandomState(1000000 + k), k = 0..1"


def _ladder_script():
    spec = importlib.util.spec_from_file_location(
        "train_ladder_rl", _SCRIPT.with_name("train_ladder_rl.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_ladder_potential_counts_bars_and_distance():
    pytest.importorskip("stable_baselines3", reason="stable-baselines3 not installed (extra 'rl')")
    module = _ladder_script()
    x0 = 0.24934477442701267  # the regular spacing (m)
    obs = {"hand_to_next_bar": np.array([2 * x0, 0.0]), "bars_reached": np.array([0.0])}
    assert module.ladder_potential(obs) == pytest.approx(1.0)  # 10 x 0.1 at twice the spacing
    obs = {"hand_to_next_bar": np.zeros(2), "bars_reached": np.array([2.0])}
    assert module.ladder_potential(obs) == pytest.approx(30.0)  # two bars, on the axis


def test_ladder_residual_env_applies_the_feed_forward(gait_plans):
    module = _ladder_script()
    env = module.ResidualLadder(3, seed=0, residual=True)
    obs, _ = env.reset()
    assert obs.shape == env.observation_space.shape and obs[-1] == pytest.approx(0.0)
    ff = env._ff.copy()
    _, _, _, _, info = env.step(np.zeros(2))
    # a zero residual applies the gait's feed-forward (supply fractions of the motors' 24 V)
    phys = env.env.physics
    np.testing.assert_allclose(phys.data.ctrl / phys.model.actuator_ctrlrange[:, 1], ff, rtol=1e-12)
    assert np.abs(ff).max() > 0.01  # the planned swing drives the motors from the start
    assert info["bars_reached"] == 0 and info["status"] == "running"


def test_sb3_seeding_follows_the_scripts_convention(train_rl):
    """PPO(seed=s) calls VecEnv.seed(s): training env i then starts from RandomState(1000 s + i)."""
    from brachiation_mj.suite import batched

    venv = train_rl.SB3VecEnv(batched.make("swing_grasp_rl", num_envs=2, seed=0))
    assert venv.seed(2) == [2000, 2001]
    expected, _ = batched.make("swing_grasp_rl", num_envs=2, seed=2000).reset()
    np.testing.assert_array_equal(venv.reset(), expected)
