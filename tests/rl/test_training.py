"""swing_grasp_rl (suite/swing_rl.py), batched, and brachiation_mj.rl (the SB3 adapter, shaping,
the curriculum, training, run directories loaded again, evaluate and view --policy)."""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math

import numpy as np
import pytest
from absl.testing import absltest
from dm_env import test_utils

from brachiation_mj import suite
from brachiation_mj.suite import swing_rl
from brachiation_mj.suite.swing_rl import CONTROL_TIMESTEP, NEAR_MARGIN, SUB_STEPS, shaped_reward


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
        0.5 * far + 0.05, rel=1e-12
    )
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
                np.testing.assert_array_equal(fine.physics.velocities(), coarse.physics.velocities())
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
    envs = [suite.load("brachiation", "swing_grasp_rl", task_kwargs={"random": 7 + i}) for i in range(B)]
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
            np.testing.assert_allclose(obs[i, :6], np.float32(last[i].observation["orientations"]), rtol=0, atol=0)
    assert ends >= 8


# ---------------------------------------------------------------- brachiation_mj.rl
@pytest.fixture(scope="module")
def sb3():
    return pytest.importorskip("stable_baselines3", reason="stable-baselines3 not installed (extra 'rl')")


def test_adapter_follows_sb3_vecenv_contract(sb3):
    from brachiation_mj.rl.sb3_env import SB3VecEnv
    from brachiation_mj.suite import batched

    B = 3
    venv = SB3VecEnv(batched.make("swing_grasp_rl", num_envs=B, seed=0, time_limit=0.05))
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


@pytest.fixture(scope="module")
def tiny_run(sb3, tmp_path_factory):
    """A 2048-step PPO run through `brachiation-mj train swing --json`: (run dir, stdout, stderr)."""
    from brachiation_mj.cli.main import main

    out = tmp_path_factory.mktemp("rl") / "run"
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = main(
            [
                "train",
                "swing",
                "--steps",
                "2048",
                "--num-envs",
                "8",
                "--n-steps",
                "64",
                "--batch-size",
                "256",
                "--log-every",
                "256",
                "--eval-episodes",
                "4",
                "--out",
                str(out),
                "--json",
            ]
        )
    assert code == 0, stderr.getvalue()
    return out, stdout.getvalue(), stderr.getvalue()


def test_tiny_training_run_writes_curve_policy_and_evaluation(tiny_run):
    out, stdout, stderr = tiny_run
    for name in ("curve.csv", "curve.png", "policy.zip", "vecnormalize.pkl", "evaluation.json", "config.json"):
        assert (out / name).stat().st_size > 0, name
    assert not list(out.glob(".*.tmp"))  # no temporary file left
    assert stderr == ""  # --json: no progress
    with open(out / "curve.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    steps = [int(r["steps"]) for r in rows]
    # a row at each 256 steps in which episodes ended (8 envs step 8 transitions at a time)
    assert steps == sorted(set(steps)) and all(n % 256 == 0 and 0 < n <= 2048 for n in steps)
    # the rows count every finished episode's steps: 8 envs x 256 steps, less each env's
    # unfinished episode (< 150 steps: 1.5 s at 10 ms)
    lengths = [float(r["mean_length"]) for r in rows]
    finished = sum(int(r["episodes"]) * n for r, n in zip(rows, lengths))
    assert 2048 - 8 * 149 <= finished <= 2048 and all(1 <= n <= 150 for n in lengths)
    assert sum(int(r["episodes"]) for r in rows) >= 8  # each env ended its first episode
    for r in rows:
        assert float(r["success_rate"]) * int(r["episodes"]) == pytest.approx(
            round(float(r["success_rate"]) * int(r["episodes"])), abs=1e-9
        )  # grasps / episodes
        assert (float(r["capture_radius_m"]), float(r["max_grasp_speed_mps"])) == (0.005, 0.2)
    evaluation = json.loads((out / "evaluation.json").read_text())
    assert evaluation["episodes"] == 4 and len(evaluation["episodes_detail"]) == 4
    assert [e["seed"] for e in evaluation["episodes_detail"]] == [10**6 + k for k in range(4)]
    statuses = [e["status"] for e in evaluation["episodes_detail"]]
    assert evaluation["success_rate"] == statuses.count("grasped") / 4
    assert sum(evaluation["failures"].values()) == 4 - statuses.count("grasped")
    assert evaluation["grasp_test"] == {"capture_radius_m": 0.005, "max_grasp_speed_mps": 0.2}
    assert json.loads(stdout) == {k: v for k, v in evaluation.items() if k != "episodes_detail"}
    config = json.loads((out / "config.json").read_text())
    assert config["steps_trained"] == 2048 and config["hyperparameters"]["num_envs"] == 8
    # self-describing: what rebuilds the policy's environment
    assert {k: config[k] for k in ("kind", "task", "task_kwargs", "policy", "normalizer", "residual")} == {
        "kind": "swing",
        "task": "swing_grasp_rl",
        "task_kwargs": {},
        "policy": "policy.zip",
        "normalizer": "vecnormalize.pkl",
        "residual": None,
    }


def test_a_loaded_run_reproduces_its_evaluation(tiny_run):
    """policy.zip and vecnormalize.pkl loaded again act as the trained policy did: the run's
    own evaluation episodes, bit for bit; evaluation episode k is RandomState(seed + k)."""
    from brachiation_mj.rl.runs import evaluate_run, load_run

    out = tiny_run[0]
    evaluation = json.loads((out / "evaluation.json").read_text())
    run = load_run(out)
    assert run.kind == "swing" and run.task == "swing_grasp_rl" and run.feed_forward is None
    assert run.normalizer is not None and not run.normalizer.training
    again = evaluate_run(run, 4, 10**6)
    assert json.loads(json.dumps(again)) == evaluation
    # episodes 1 and 2 alone, from --seed 1000001: the same episodes (the returns to the
    # rounding of the policy's float32 products, which differs with the batch: 2e-9 measured)
    later = evaluate_run(run, 2, 10**6 + 1)
    assert later["seeds"] == "RandomState(1000001 + k), k = 0..1"
    for a, b in zip(later["episodes_detail"], evaluation["episodes_detail"][1:3], strict=True):
        assert (a["seed"], a["status"], a["steps"]) == (b["seed"], b["status"], b["steps"])
        assert a["return"] == pytest.approx(b["return"], rel=1e-7)


def test_evaluate_cli_prints_the_success_rate_and_failures(tiny_run, capsys):
    from brachiation_mj.cli.main import main

    out = tiny_run[0]
    evaluation = json.loads((out / "evaluation.json").read_text())
    assert main(["evaluate", "--policy", str(out), "--episodes", "4", "--json"]) == 0
    captured = capsys.readouterr()
    assert captured.err == ""
    assert json.loads(captured.out) == {k: v for k, v in evaluation.items() if k != "episodes_detail"}
    assert main(["evaluate", "--policy", str(out), "--episodes", "4"]) == 0
    lines = capsys.readouterr().out.splitlines()
    grasped = round(4 * evaluation["success_rate"])
    assert lines[0] == (
        f"swing_grasp_rl: {grasped}/4 grasped (success rate {evaluation['success_rate']:.1%}), "
        "seeds RandomState(1000000 + k), k = 0..3"
    )
    by = ", ".join(f"{k} {n}" for k, n in sorted(evaluation["failures"].items())) or "none"
    assert lines[1] == f"  failures: {by}"
    assert lines[2] == "  the task's grasp test: within 5 mm of the bar's axis, slower than 0.2 m/s"


def test_view_policy_drives_the_viewer_session_as_evaluated(tiny_run):
    """The viewer's session (what `view --policy RUN_DIR` runs, here without a window) with the
    run's policy: its first episode from seed 10**6 is evaluation episode 0 (the dm_control
    task equals the batched env), the same outcome, steps and return (to the rounding of the
    policy's float32 products, which differs between a batch of 1 and of 4: 4e-9 measured)."""
    from brachiation_mj.render import viewer
    from brachiation_mj.rl.runs import load_run, viewer_policy

    out = tiny_run[0]
    first = json.loads((out / "evaluation.json").read_text())["episodes_detail"][0]
    run = load_run(out)
    session = viewer.Session(run.task, viewer_policy(run), seed=10**6, task_kwargs=run.task_kwargs)
    env = session.load()
    ts, steps, ret = env.reset(), 0, 0.0
    while not ts.last():
        ts = env.step(session(ts))
        steps += 1
        ret += ts.reward
    assert (env.task.outcome.status, steps) == (first["status"], first["steps"])
    assert ret == pytest.approx(first["return"], rel=1e-7)


def test_view_policy_without_a_display_is_one_clear_line(tiny_run):
    import os
    import subprocess
    import sys
    from pathlib import Path

    repo = Path(__file__).resolve().parents[2]
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["PYTHONPATH"] = str(repo)
    proc = subprocess.run(
        [sys.executable, "-m", "brachiation_mj.cli", "view", "--policy", str(tiny_run[0])],
        env=env,
        cwd=repo,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.strip().splitlines() == [
        "brachiation-mj view: error: the viewer needs a display: neither DISPLAY nor WAYLAND_DISPLAY "
        "is set (run it on a desktop, over `ssh -X`, or under Xvfb: `xvfb-run -s '-screen 0 "
        "1280x1024x24' brachiation-mj view`)"
    ]


def test_bad_run_directories_are_named(sb3, tmp_path, capsys):
    from brachiation_mj.cli.main import main
    from brachiation_mj.errors import ParameterError
    from brachiation_mj.rl.runs import load_run

    with pytest.raises(ParameterError, match=f"run directory not found: '{tmp_path / 'missing'}'"):
        load_run(tmp_path / "missing")
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(
        ParameterError,
        match=f"'{empty}' holds no trained policy: neither "
        f"'{empty / 'policy.zip'}' nor '{empty / 'config.json'}' exists",
    ):
        load_run(empty)
    (empty / "config.json").write_text(json.dumps({"kind": "swing", "task": "swing_grasp_rl", "policy": "policy.zip"}))
    with pytest.raises(
        ParameterError, match=f"run directory '{empty}' lacks its policy: '{empty / 'policy.zip'}' not found"
    ):
        load_run(empty)
    (empty / "config.json").write_text(json.dumps({"task": "swing_grasp_rl"}))
    with pytest.raises(ParameterError, match="does not describe a policy"):
        load_run(empty)
    (empty / "config.json").unlink()
    (empty / "policy.zip").write_text("not a zip")
    with pytest.raises(ParameterError, match=f"run directory '{empty}' has a policy but no config.json"):
        load_run(empty)
    (empty / "config.json").write_text(json.dumps({"kind": "swing", "task": "swing_grasp_rl", "policy": "policy.zip"}))
    with pytest.raises(ParameterError, match=f"'{empty / 'policy.zip'}' is not a Stable-Baselines3 PPO policy"):
        load_run(empty)
    assert main(["evaluate", "--policy", str(tmp_path / "missing")]) == 2
    assert capsys.readouterr().err == (
        f"brachiation-mj evaluate: error: run directory not found: '{tmp_path / 'missing'}'\n"
    )


def test_bad_arguments_exit_with_a_message(sb3, capsys):
    from brachiation_mj.cli.main import main

    assert main(["train", "swing", "--minutes", "-1"]) == 2
    assert capsys.readouterr().err == "brachiation-mj train: error: minutes must be > 0, got -1.0\n"
    assert main(["train", "swing", "--seed", "999"]) == 2
    assert capsys.readouterr().err == "brachiation-mj train: error: seed must be <= 998, got 999\n"
    assert main(["train", "swing", "--num-envs", "0"]) == 2
    assert capsys.readouterr().err == "brachiation-mj train: error: num_envs must be >= 1, got 0\n"
    with pytest.raises(SystemExit) as exc:
        main(["train", "swing", "--task", "swing"])
    assert exc.value.code == 2
    assert (
        "argument --task: invalid choice: 'swing' (choose from 'swing_grasp', 'swing_grasp_exact', 'swing_grasp_rl')"
    ) in capsys.readouterr().err


def test_variant_registered():
    assert ("brachiation", "swing_grasp_rl") in suite.ALL_TASKS
    assert swing_rl.swing_grasp_rl is suite.SUITE["swing_grasp_rl"]


# ---------------------------------------------------------------- potential-based shaping
def test_potential_shaping_telescopes_and_keeps_the_grasp(sb3):
    """r' = r_grasp + gamma Phi(s') - Phi(s): the discounted sum over an episode is
    gamma^T Phi(s_T) - Phi(s_0) (+ the discounted grasp reward); Phi = 0 after a termination."""
    from brachiation_mj.rl.shaping import potential, shaped_rewards

    rng = np.random.default_rng(3)
    gamma, T = 0.99, 40
    obs = rng.normal(0.0, 0.2, (T + 1, 14))
    phi = potential(obs, 10.0)
    assert phi.shape == (T + 1,) and (phi > 0).all() and (phi <= 10.0).all()
    none = np.zeros(T, dtype=bool)
    task_rewards = rng.uniform(0, 1, T)  # the task's per-step terms are dropped
    r = shaped_rewards(task_rewards, none, none, phi[:-1], phi[1:], gamma)
    discounted = float(np.sum(gamma ** np.arange(T) * r))
    assert discounted == pytest.approx(gamma**T * phi[-1] - phi[0], abs=1e-12)
    # a grasp at the last step: its reward stays, the absorbing state's potential is 0
    grasp = none.copy()
    grasp[-1] = True
    r = shaped_rewards(np.full(T, 86.0), grasp, grasp, phi[:-1], phi[1:], gamma)
    assert r[-1] == pytest.approx(86.0 - phi[-2], abs=1e-12)
    np.testing.assert_allclose(r[:-1], gamma * phi[1:-1] - phi[:-2], atol=1e-12)
    # Phi is swing_grasp_rl's step reward (scaled): 10 at the axis at rest
    at_bar = np.zeros((1, 14))
    assert potential(at_bar, 10.0)[0] == pytest.approx(10.0)


def test_potential_shaping_wrapper_on_the_adapter(sb3):
    from brachiation_mj.rl.sb3_env import SB3VecEnv
    from brachiation_mj.rl.shaping import PotentialShaping, potential
    from brachiation_mj.suite import batched

    B, gamma = 3, 0.99
    venv = SB3VecEnv(batched.make("swing_grasp_rl", num_envs=B, seed=0, time_limit=0.05))
    shaped = PotentialShaping(venv, gamma, 10.0)
    obs = shaped.reset()
    for _ in range(5):
        shaped.step_async(np.zeros((B, 2), dtype=np.float32))
        nxt, rewards, dones, infos = shaped.step_wait()
        last = np.array([i["terminal_observation"] if d else o for i, d, o in zip(infos, dones, nxt)])
        expected = gamma * potential(last, 10.0) - potential(obs, 10.0)
        np.testing.assert_allclose(rewards, expected, rtol=1e-6, atol=1e-6)
        obs = nxt
    assert dones.all()  # the 0.05 s limit: truncated, s' the last observation (bootstrapped)


def test_tolerance_curriculum_moves_to_the_tasks_limits(sb3):
    from brachiation_mj.rl.curriculum import ToleranceCurriculum
    from brachiation_mj.rl.sb3_env import SB3VecEnv
    from brachiation_mj.suite import batched

    venv = SB3VecEnv(batched.make("swing_grasp_rl", num_envs=2, seed=0))
    cur = ToleranceCurriculum(venv, window=4, promote=0.5, levels=2)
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


def test_tolerance_curriculum_reaches_the_randomized_envs_tasks(sb3):
    """With --randomize (SuiteVectorEnv, dm_control tasks stepped in Python) the curriculum's
    levels reach every task's grasp test, not only an attribute of the adapter."""
    from brachiation_mj.rl.curriculum import ToleranceCurriculum
    from brachiation_mj.rl.envs import SuiteVectorEnv
    from brachiation_mj.rl.sb3_env import SB3VecEnv

    venv = SB3VecEnv(SuiteVectorEnv("swing_grasp_rl", 2, 0, randomize="realistic"))
    cur = ToleranceCurriculum(venv, window=4, promote=0.5, levels=2)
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
def test_suite_vector_env_equals_the_batched_env(sb3):
    from brachiation_mj.rl.envs import SuiteVectorEnv
    from brachiation_mj.suite import batched

    B = 3
    a = batched.make("swing_grasp_rl", num_envs=B, seed=5, time_limit=0.2)
    b = SuiteVectorEnv("swing_grasp_rl", B, 5, time_limit=0.2)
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
        env = suite.load("brachiation", "swing_grasp_rl", task_kwargs={"random": seed, "randomize": "realistic"})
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
    from brachiation_mj.errors import ParameterError
    from brachiation_mj.suite import batched

    with pytest.raises(ParameterError, match="randomize"):
        batched.make("swing_grasp_rl", num_envs=1, seed=0, randomize="realistic")


def test_reference_evaluation_reads_the_observation(sb3, least_effort):
    """evaluate_reference: the planned swing tracked from the observations on the evaluation
    seeds; nominal swing_grasp_rl (10 ms): the TVLQR grasps, each grasp within the task's limits."""
    from brachiation_mj.rl.evaluation import evaluate_reference

    result = evaluate_reference(least_effort.trajectory, "swing_grasp_rl", 2, "tvlqr")
    assert result["statuses"] == ["grasped", "grasped"] and result["success_rate"] == 1.0
    assert all(0.5 < t < 0.75 for t in result["grasp_time_s"])  # the plan's T is 0.646 s
    assert all(v <= 0.2 for v in result["impact_speed_mps"])
    assert result["seeds"] == "RandomState(1000000 + k), k = 0..1"


def test_ladder_potential_counts_bars_and_distance(sb3):
    from brachiation_mj.rl.ladder_env import ladder_potential

    x0 = 0.24934477442701267  # the regular spacing (m)
    obs = {"hand_to_next_bar": np.array([2 * x0, 0.0]), "bars_reached": np.array([0.0])}
    assert ladder_potential(obs) == pytest.approx(1.0)  # 10 x 0.1 at twice the spacing
    obs = {"hand_to_next_bar": np.zeros(2), "bars_reached": np.array([2.0])}
    assert ladder_potential(obs) == pytest.approx(30.0)  # two bars, on the axis


def test_ladder_residual_env_applies_the_feed_forward(sb3, gait_plans):
    from brachiation_mj.rl.ladder_env import ResidualLadder

    env = ResidualLadder(3, seed=0, residual=True)
    obs, _ = env.reset()
    assert obs.shape == env.observation_space.shape and obs[-1] == pytest.approx(0.0)
    ff = env.feed_forward_action.copy()
    _, _, _, _, info = env.step(np.zeros(2))
    # a zero residual applies the gait's feed-forward (supply fractions of the motors' 24 V)
    phys = env.env.physics
    np.testing.assert_allclose(phys.data.ctrl / phys.model.actuator_ctrlrange[:, 1], ff, rtol=1e-12)
    assert np.abs(ff).max() > 0.01  # the planned swing drives the motors from the start
    assert info["bars_reached"] == 0 and info["status"] == "running"


def test_sb3_seeding_follows_the_runs_convention(sb3):
    """PPO(seed=s) calls VecEnv.seed(s): training env i then starts from RandomState(1000 s + i)."""
    from brachiation_mj.rl.sb3_env import SB3VecEnv
    from brachiation_mj.suite import batched

    venv = SB3VecEnv(batched.make("swing_grasp_rl", num_envs=2, seed=0))
    assert venv.seed(2) == [2000, 2001]
    expected, _ = batched.make("swing_grasp_rl", num_envs=2, seed=2000).reset()
    np.testing.assert_array_equal(venv.reset(), expected)


def test_a_residual_run_saves_its_planned_swing_and_loads_again(sb3, least_effort, tmp_path):
    """A residual run keeps the planned swing beside its policy (trajectory.npz): loaded again,
    the feed-forward is rebuilt from it and the run's evaluation episodes come out the same."""
    from brachiation_mj.rl.config import Hyperparameters, TrainConfig
    from brachiation_mj.rl.runs import evaluate_run, load_run
    from brachiation_mj.rl.training import train

    plan = least_effort.trajectory.save(tmp_path / "plan.npz")
    out = tmp_path / "residual"
    config = TrainConfig(
        out=out,
        steps=512,
        residual=True,
        trajectory=plan,
        eval_episodes=2,
        log_every=256,
        hyperparameters=Hyperparameters(num_envs=4, n_steps=64, batch_size=128),
    )
    evaluation = train(config)
    recorded = json.loads((out / "config.json").read_text())
    assert recorded["residual"]["scale"] == 0.5 and recorded["residual"]["trajectory"] == "trajectory.npz"
    run = load_run(out)
    np.testing.assert_array_equal(run.feed_forward.trajectory.u, least_effort.trajectory.u)
    assert run.feed_forward.time_limit_s == 1.5
    assert json.loads(json.dumps(evaluate_run(run, 2, 10**6))) == json.loads(json.dumps(evaluation))
    (out / "trajectory.npz").unlink()
    from brachiation_mj.errors import ParameterError

    with pytest.raises(
        ParameterError, match=f"run directory '{out}' lacks its planned swing: '{out / 'trajectory.npz'}' not found"
    ):
        load_run(out)
