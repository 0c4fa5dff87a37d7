"""The robustness Monte Carlo (``brachiation-mj robustness``) and the task's randomize option."""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pytest

from brachiation_mj import suite
from brachiation_mj.cli.main import main
from brachiation_mj.errors import ParameterError
from brachiation_mj.mjcf.hands import MAX_GRASP_SPEED
from brachiation_mj.sim import scenario as sc
from brachiation_mj.studies import robustness as rb


def _fields(model: mujoco.MjModel) -> dict[str, bytes]:
    return {
        n: getattr(model, n).tobytes()
        for n in dir(model)
        if not n.startswith("_") and isinstance(getattr(model, n), np.ndarray)
    }


@pytest.fixture(scope="module")
def traj(least_effort):
    return least_effort.trajectory


def _robustness(trajectory_path, *args: str) -> int:
    """The exit code of ``brachiation-mj robustness --trajectory <trajectory_path> <args>``."""
    return main(["robustness", "--trajectory", str(trajectory_path), *args])


# --- the task's randomize option -------------------------------------------------------------


def test_randomize_restores_the_model_exactly_after_many_resets():
    env = suite.load("brachiation", "swing_grasp", task_kwargs={"random": 5, "randomize": "realistic"})
    nominal = suite.load("brachiation", "swing_grasp", task_kwargs={"random": 5})
    masses = set()
    for _ in range(6):  # the same steps in both (the hand rule opens and closes geoms)
        env.reset()
        env.step(np.zeros(2))
        nominal.reset()
        nominal.step(np.zeros(2))
        masses.add(float(env.physics.model.body("arm1").mass[0]))
        assert _fields(env.physics.model.ptr) != _fields(nominal.physics.model.ptr)  # the draw
    before = _fields(nominal.physics.model.ptr)
    assert len(masses) == 6  # a new draw at every reset
    env.task.restore_model(env.physics)
    after = _fields(env.physics.model.ptr)
    assert [k for k in before if after[k] != before[k]] == []


def test_randomize_same_seed_same_episodes_and_reseed_equals_fresh_env():
    def episodes(env, n=2, steps=40):
        out = []
        for _ in range(n):
            ts = env.reset()
            obs = [np.concatenate(list(ts.observation.values()))]
            for k in range(steps):
                ts = env.step(np.array([0.3, -0.2]) * np.sin(0.1 * k))
                obs.append(np.concatenate(list(ts.observation.values())))
            out.append((env.task.draw_seed, np.array(obs), env.physics.model.body_mass.copy()))
        return out

    kw = {"random": 9, "randomize": sc.REALISTIC}
    a = episodes(suite.load("brachiation", "swing_grasp", task_kwargs=kw))
    b = episodes(suite.load("brachiation", "swing_grasp", task_kwargs=kw))
    reused = suite.load("brachiation", "swing_grasp", task_kwargs={"random": 1, "randomize": sc.REALISTIC})
    episodes(reused, 1)
    reused.task.reseed(9)
    c = episodes(reused)
    for x, y, z in zip(a, b, c):
        assert x[0] == y[0] == z[0]
        np.testing.assert_array_equal(x[1], y[1])
        np.testing.assert_array_equal(x[1], z[1])
        np.testing.assert_array_equal(x[2], y[2])
    assert a[0][0] != a[1][0]


def test_randomize_observations_come_from_the_encoders_and_actions_are_delayed():
    scen = sc.Scenario(encoder=2000, delay=0.004)  # 2 control steps of 2 ms
    env = suite.load("brachiation", "swing_grasp_exact", task_kwargs={"random": 0, "randomize": scen})
    r = 2 * np.pi / 2000
    ts = env.reset()
    applied = []
    actions = [np.array([0.1 * (k + 1), -0.05 * (k + 1)]) for k in range(6)]
    for a in actions:
        ts = env.step(a)
        applied.append(env.physics.data.ctrl.copy() / 24.0)
        q = np.arctan2(ts.observation["orientations"][:3], ts.observation["orientations"][3:])
        np.testing.assert_allclose(q / r, np.round(q / r), atol=1e-6)  # quantized angles
        assert not np.allclose(q, env.physics.angles(), atol=1e-9)
    # the motor gets the command of two steps before (the first command before that)
    # ctrl order is the action order (U2's motor, then U3's)
    assert [env.physics.model.actuator(i).name for i in range(2)] == ["shoulder2_motor", "shoulder1_motor"]
    expected = [actions[0], actions[0], actions[0], actions[1], actions[2], actions[3]]
    np.testing.assert_allclose(applied, expected, atol=1e-12)


def test_randomize_bad_value_is_named():
    with pytest.raises(ParameterError, match="'windy'"):
        suite.load("brachiation", "swing_grasp", task_kwargs={"randomize": "windy"})
    with pytest.raises(ParameterError, match="randomize"):
        suite.load("brachiation", "swing_grasp", task_kwargs={"randomize": 3})


# --- the study -------------------------------------------------------------------------------


def test_reused_env_chunk_equals_fresh_episodes_and_replay_reproduces_a_failure(traj):
    """Seed 0's run, episodes 10-13: the PD misses episode 12 (time limit: the hand passes the
    bar), TVLQR grasps it. A chunk (one env and controller reused) gives what a fresh
    environment per seed gives, and the replay of episode 12 alone reproduces it exactly."""
    chunk = rb.run_chunk((traj, "pd", sc.REALISTIC, [(k, k) for k in range(10, 14)], {}))
    fresh = [rb.run_episode(rb.make_controller("pd", traj), sc.REALISTIC, k) for k in range(10, 14)]
    for e, o in zip(chunk, fresh):
        assert (e.status, e.time_s, e.impact_speed_mps, e.tip_distance_m) == (
            o.status,
            o.time_s,
            o.impact_speed_mps,
            o.tip_distance_m,
        )
    failed = [e for e in chunk if not e.grasped]
    assert [e.index for e in failed] == [12] and failed[0].status == "time_limit"
    again = rb.replay(traj, "pd", sc.REALISTIC, seed=0, index=12, episodes=20)
    assert again == failed[0]
    assert again.draw["mu1_nms"] == failed[0].draw["mu1_nms"] and 0 <= again.draw["mu1_nms"] <= 0.02
    assert rb.replay(traj, "tvlqr", sc.REALISTIC, seed=0, index=12, episodes=20).grasped
    with pytest.raises(ParameterError, match="replay episode 20 does not exist"):
        rb.replay(traj, "pd", sc.REALISTIC, seed=0, index=20, episodes=20)


def test_robustness_options_are_checked_and_their_default_sensing_is_the_policys(traj):
    for bad, match in (
        ({"tau": 0.0}, "tau"),
        ({"supply": -12.0}, "supply"),
        ({"plan_relative": "yes"}, "plan_relative"),
        ({"workers": -1}, "workers"),
        ({"scheduler": 8786}, "scheduler"),
        ({"plant": "x.toml"}, "plant must be a Plant"),
    ):
        with pytest.raises(ParameterError, match=match):
            rb.RobustnessOptions(**bad)
    with pytest.raises(ParameterError, match=r"unknown option\(s\) \['plnt'\] of RobustnessOptions"):
        rb.evaluate_many(traj, [("tvlqr", "r", sc.REALISTIC)], 1, plnt=None)
    items = [(k, k) for k in range(2)]
    default = rb.run_chunk((traj, "tvlqr", sc.REALISTIC, items, {}))
    assert rb.run_chunk((traj, "tvlqr", sc.REALISTIC, items, rb.RobustnessOptions().sensing())) == default
    results, _ = rb.evaluate_many(traj, [("tvlqr", "r", sc.REALISTIC)], 2, 0, rb.RobustnessOptions(workers=0))
    assert list(results[0].episodes) == default


def test_local_cluster_equals_serial(traj):
    jobs = [("tvlqr", "realistic", sc.REALISTIC)]
    serial, info0 = rb.evaluate_many(traj, jobs, 4, seed=30, workers=0)
    parallel, info2 = rb.evaluate_many(traj, jobs, 4, seed=30, workers=2)
    assert info0["serial"] and not info2["serial"] and info2["workers"] == 2
    assert info2["chunk_size"] == rb.chunk_size(4, 2) == 1
    assert serial[0].episodes == parallel[0].episodes
    assert [e.seed for e in serial[0].episodes] == [30, 31, 32, 33]


def test_chunk_size():
    assert rb.chunk_size(1000, 2) == 50 and rb.chunk_size(200, 2) == 25 and rb.chunk_size(3, 8) == 1


def test_cli_json_keys_and_statistics(traj, tmp_path, capsys):
    path = traj.save(tmp_path / "swing.npz")
    plot = tmp_path / "hist.png"
    assert _robustness(path, "--episodes", "3", "--seed", "10", "--workers", "0", "--json", "--plot", str(plot)) == 0
    out = capsys.readouterr()
    assert out.err == ""
    doc = json.loads(out.out)
    assert set(doc) == {"scenario", "levels", "episodes", "seed", "engine", "controllers"}
    assert doc["levels"] == sc.levels_dict(sc.REALISTIC)
    assert set(doc["controllers"]) == {"pd", "tvlqr"}
    for name, r in doc["controllers"].items():
        assert r["episodes"] == 3 and r["seeds"] == [10, 12]
        assert r["successes"] + sum(r["failures"].values()) == 3
        assert len(r["failed_episodes"]) == sum(r["failures"].values())
        for key in ("grasp_time_s", "impact_speed_mps"):
            assert set(r[key]) == {"mean", "std", "min", "max"}
        # seeds 10-12 are deterministic: pd fails seed 12 (below), tvlqr grasps all three
        assert r["successes"] == {"pd": 2, "tvlqr": 3}[name]
        v, t = r["impact_speed_mps"], r["grasp_time_s"]
        assert 0.0 < v["min"] <= v["mean"] <= v["max"] <= MAX_GRASP_SPEED
        # caught while docking, in the swing's last 0.1 s (here 0.582-0.630 s of 0.646 s)
        assert traj.T - 0.1 < t["min"] <= t["mean"] <= t["max"] <= traj.T
    fail = doc["controllers"]["pd"]["failed_episodes"][0]  # episode 2 = seed 12 (the replay test)
    assert (fail["index"], fail["seed"], fail["status"]) == (2, 12, "time_limit")
    assert doc["controllers"]["tvlqr"]["successes"] == 3
    assert plot.stat().st_size > 1000 and not list(tmp_path.glob(".*tmp"))


def test_cli_sweep_and_replay(traj, tmp_path, capsys):
    path = traj.save(tmp_path / "swing.npz")
    plot = tmp_path / "sweep.png"
    delay_sweep = ("--scenario", "nominal", "--controller", "tvlqr", "--sweep", "delay", "0:0.01:0.005")
    assert _robustness(path, "--episodes", "2", *delay_sweep, "--workers", "0", "--json", "--plot", str(plot)) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["sweep"]["levels"] == [0.0, 0.005, 0.01]
    assert doc["sweep"]["success_rate"] == {"tvlqr": [1.0, 1.0, 1.0]}
    assert [r["levels"]["delay_s"] for r in doc["results"]] == [0.0, 0.005, 0.01]
    assert plot.stat().st_size > 1000
    # the text table states its episodes, seeds and failures by reason, as the JSON does
    assert _robustness(path, "--episodes", "2", "--seed", "11", *delay_sweep, "--workers", "0") == 0
    out = capsys.readouterr().out
    assert "failures by reason (2 episodes a level, seeds 11..12 at every level):" in out
    assert "tvlqr at 0: none" in out and "tvlqr at 0.01: none" in out
    assert (
        _robustness(path, "--episodes", "13", "--seed", "0", "--controller", "pd", "--replay-episode", "12", "--json")
        == 0
    )
    doc = json.loads(capsys.readouterr().out)
    (e,) = doc["episodes"]
    assert (e["index"], e["seed"], e["status"]) == (12, 12, "time_limit")


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--scenario", "windy"], "unknown scenario 'windy'"),
        (["--controller", "mpc"], "'mpc'"),
        (["--mass", "-0.1"], "--mass must be a finite number >= 0, got -0.1"),
        (["--delay", "nan"], "--delay must be a finite number >= 0, got nan"),
        (["--mass", "1.5"], "mass level must be in [0, 1), got 1.5"),
        (["--sweep", "wind", "0:1:0.5"], "unknown sweep factor 'wind'"),
        (["--sweep", "mass", "0.2:0:0.02"], "reversed"),
        (["--sweep", "mass", ""], "empty"),
        # a leading space: argparse would take "-0.01:..." for an option
        (["--sweep", "delay", " -0.01:0.01:0.01"], "delay level must be >= 0"),
        (["--replay-episode", "5", "--episodes", "5"], "--replay-episode 5 does not exist: the run has episodes 0..4"),
        (["--replay-episode", "-1"], "--replay-episode -1 does not exist"),
        (["--episodes", "0"], "--episodes must be >= 1, got 0"),
        (["--workers", "-1"], "--workers must be >= 0, got -1"),
    ],
)
def test_cli_bad_input(argv, message, tmp_path, capsys):
    assert _robustness(tmp_path / "none.npz", *argv) == 2
    assert message in capsys.readouterr().err


def test_more_workers_than_the_scheduler_has(traj, tmp_path, capsys):
    distributed = pytest.importorskip("distributed")
    path = traj.save(tmp_path / "swing.npz")
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        address = cluster.scheduler_address
        assert _robustness(path, "--episodes", "1", "--json", "--scheduler", address, "--workers", "3") == 2
    err = capsys.readouterr().err
    assert "has 1 worker(s); 3 were asked for" in err


def test_simulate_and_track_take_the_controller(traj, tmp_path, capsys):
    """tvlqr is the default of both; --controller pd gives the PD (a different swing)."""
    path = traj.save(tmp_path / "swing.npz")
    got = {}
    for c in ("tvlqr", "pd"):
        extra = [] if c == "tvlqr" else ["--controller", c]
        assert (
            main(
                [
                    "simulate",
                    "--trajectory",
                    str(path),
                    "--task",
                    "swing_grasp_exact",
                    "--episodes",
                    "1",
                    "--json",
                    *extra,
                ]
            )
            == 0
        )
        sim = json.loads(capsys.readouterr().out)
        assert sim["controller"] == c and sim["success_rate"] == 1.0
        assert main(["track", "--trajectory", str(path), "--json", *extra]) == 0
        got[c] = json.loads(capsys.readouterr().out)
        assert got[c]["controller"] == c
        assert got[c]["hook2_distance_m"] < 0.005 and got[c]["hook2_speed_mps"] < 0.05
    assert got["tvlqr"]["hook2_distance_m"] != got["pd"]["hook2_distance_m"]


def test_a_chunk_on_the_papers_plant_equals_the_default_and_another_plant_is_simulated(traj):
    from brachiation_mj.sysid.plant import PAPER_PLANT

    items = [(k, k) for k in range(3)]
    default = rb.run_chunk((traj, "tvlqr", sc.REALISTIC, items, {}))
    paper = rb.run_chunk((traj, "tvlqr", sc.REALISTIC, items, {}, PAPER_PLANT))
    assert [(e.status, e.time_s, e.impact_speed_mps) for e in paper] == [
        (e.status, e.time_s, e.impact_speed_mps) for e in default
    ]
    weak = PAPER_PLANT.with_values({"Kt2": 0.3 * PAPER_PLANT.value("Kt2"), "Kt3": 0.3 * PAPER_PLANT.value("Kt3")})
    other = rb.run_chunk((traj, "tvlqr", sc.REALISTIC, items, {}, weak))
    assert [e.time_s for e in other] != [e.time_s for e in default]
    with pytest.raises(ParameterError, match="plant must be a Plant"):
        rb.evaluate_many(traj, [("tvlqr", "r", sc.REALISTIC)], 1, workers=0, plant="x.toml")
