"""Gymnasium registration through shimmy (optional extra ``gym``)."""

from __future__ import annotations

import subprocess
import sys
import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium", reason="gymnasium not installed (extra 'gym')")
pytest.importorskip("shimmy", reason="shimmy not installed (extra 'gym')")

from gymnasium.utils.env_checker import check_env  # noqa: E402
from gymnasium.wrappers import FlattenObservation  # noqa: E402

import brachiation_mj.suite.gym  # noqa: E402  (registers the ids)


@pytest.mark.parametrize("env_id", sorted(brachiation_mj.suite.gym.ENV_IDS))
@pytest.mark.parametrize("flat", [False, True])
def test_env_checker_passes_without_any_warning(env_id, flat):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gymnasium.make(env_id, flat_observation=flat)
        check_env(env.unwrapped, skip_render_check=True)
    assert env.action_space.dtype == np.float32 and env.action_space.shape == (2,)
    np.testing.assert_array_equal(env.action_space.low, [-1.0, -1.0])
    np.testing.assert_array_equal(env.action_space.high, [1.0, 1.0])
    spaces = [env.observation_space] if flat else list(env.observation_space.values())
    assert all(
        space.dtype == np.float32 and np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high))
        for space in spaces
    )
    if not flat:
        np.testing.assert_array_equal(env.observation_space["orientations"].low, -1.0)
        limit = 20 * 1.2 if "Ladder" in env_id else 1.5  # the ladder: 1.2 s for each of 20 swings
        np.testing.assert_allclose(env.observation_space["time_remaining"].high, [limit], rtol=1e-7)


@pytest.mark.parametrize("flat", [False, True])
def test_sb3_check_env_passes_without_any_warning(flat):
    pytest.importorskip("stable_baselines3", reason="stable-baselines3 not installed (extra 'rl')")
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gymnasium.make("Brachiation/SwingGrasp-v0", flat_observation=flat)
        sb3_check_env(env)
        sb3_check_env(FlattenObservation(gymnasium.make("Brachiation/SwingGrasp-v0")))


def test_flat_observation_equals_flatten_wrapper_and_dm_control_values():
    """The flat Box is FlattenObservation's (alphabetical keys), float32 of dm_control's values."""
    flat = gymnasium.make("Brachiation/SwingGrasp-v0", flat_observation=True)
    wrapped = FlattenObservation(gymnasium.make("Brachiation/SwingGrasp-v0"))
    assert flat.observation_space == wrapped.observation_space
    assert flat.observation_space.shape == (14,)  # 2 + 2 + 6 + 1 + 3
    a, _ = flat.reset(seed=3)
    b, _ = wrapped.reset(seed=3)
    np.testing.assert_array_equal(a, b)
    action = np.array([0.3, -0.2], dtype=np.float32)
    for _ in range(5):
        a = flat.step(action)[0]
        b = wrapped.step(action)[0]
    np.testing.assert_array_equal(a, b)
    assert a.dtype == np.float32
    dm = flat.unwrapped._env.task.get_observation(flat.unwrapped._env.physics)
    expected = np.concatenate([dm[k] for k in sorted(dm)]).astype(np.float32)
    np.testing.assert_array_equal(a, expected)
    # time_remaining after 5 control steps of 2 ms
    assert a[10] == pytest.approx(1.5 - 5 * 0.002, abs=1e-6)


def test_seed_fixes_initial_state_and_episode_ends():
    env = gymnasium.make("Brachiation/SwingGrasp-v0")
    a, _ = env.reset(seed=7)
    b, _ = env.reset(seed=7)
    c, _ = env.reset(seed=8)
    np.testing.assert_array_equal(a["orientations"], b["orientations"])
    assert not np.array_equal(a["orientations"], c["orientations"])
    env = gymnasium.make("Brachiation/SwingGraspExact-v0")
    env.reset(seed=0)
    for n in range(1, 800):
        obs, reward, terminated, truncated, _ = env.step(np.zeros(2))
        assert 0.0 <= reward <= 1.0
        if terminated or truncated:
            break
    assert truncated and not terminated and n == 750  # 1.5 s at 2 ms, hand still on bar_rear
    # MuJoCo's time ends at 1.5 s + 1e-15 (sum of 750 steps): time_remaining is clipped to 0
    assert obs["time_remaining"][0] == 0.0 and env.observation_space.contains(obs)


def test_core_package_does_not_import_gymnasium():
    code = "import sys, brachiation_mj, brachiation_mj.suite; print('gymnasium' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_flat_observation_must_be_a_bool():
    from brachiation_mj.errors import ParameterError

    with pytest.raises(ParameterError, match="flat_observation must be a bool, got 'yes'"):
        gymnasium.make("Brachiation/SwingGrasp-v0", flat_observation="yes")


def test_rgb_array_render_after_steps_and_checker_render_check():
    """OpenGL loads at this first render (not at import); the checker's render check passes."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gymnasium.make(
            "Brachiation/SwingGrasp-v0", render_mode="rgb_array", render_kwargs={"width": 64, "height": 48}
        )
        env.reset(seed=0)
        env.step(np.zeros(2, dtype=np.float32))
        frame = env.render()
        check_env(env.unwrapped)
    assert frame.shape == (48, 64, 3) and frame.dtype == np.uint8
    # the side camera's picture of the start posture: each link's lit colour (blue link 1, red
    # link 2, green link 3), links 1 and 2 from the bars (one height) down to the shoulder,
    # link 2 on the rear bar's side, the body hanging below the shoulder
    im = frame.astype(int)
    r, g, b = im[..., 0], im[..., 1], im[..., 2]
    links = {
        "link1": np.argwhere((b - r > 80) & (b - g > 30)),
        "link2": np.argwhere((r - g > 80) & (r - b > 80)),
        "link3": np.argwhere((g - r > 60) & (g - b > 50)),
    }
    assert all(len(px) >= 10 for px in links.values()), {k: len(v) for k, v in links.items()}
    (top1, _), (bottom1, _) = links["link1"].min(axis=0), links["link1"].max(axis=0)
    (top2, _), (bottom2, _) = links["link2"].min(axis=0), links["link2"].max(axis=0)
    assert abs(top1 - top2) <= 1 and abs(bottom1 - bottom2) <= 1
    assert links["link1"][:, 1].mean() - links["link2"][:, 1].mean() == pytest.approx(6.7, abs=1.0)
    assert links["link3"][:, 0].min() >= max(bottom1, bottom2)


def test_render_fps_is_the_control_rate_and_each_env_keeps_its_own():
    """shimmy writes control_timestep x 1000 (2.0 for a 2 ms step) into the metadata dict its
    class shares: a video wrapper would record at 2 fps, and a second env id changed the
    first's. Here each env keeps its own: its control steps per second of simulated time."""
    a = gymnasium.make("Brachiation/SwingGrasp-v0")
    assert a.metadata["render_fps"] == 500.0  # 2 ms control steps
    b = gymnasium.make("Brachiation/SwingGraspRL-v0")
    assert b.metadata["render_fps"] == 100.0 and a.metadata["render_fps"] == 500.0  # 10 ms
    a.close()
    b.close()


@pytest.mark.parametrize("env_id", brachiation_mj.suite.gym.VECTOR_IDS)
def test_make_vec_gives_the_batched_env(env_id):
    """gymnasium.make_vec with the vector entry point (and by default) builds the batched env of
    the id's task; a seeded reset starts where the batched env made directly starts, and the
    same actions give the same transitions."""
    from brachiation_mj.suite import batched

    task = brachiation_mj.suite.gym.ENV_IDS[env_id]
    envs = gymnasium.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point")
    default = gymnasium.make_vec(env_id, num_envs=2)
    direct = batched.make(task, num_envs=3)
    try:
        assert type(envs) is batched.BrachiationVectorEnv and envs.num_envs == 3
        assert type(default) is batched.BrachiationVectorEnv and default.num_envs == 2
        assert envs.unwrapped.spec.id == env_id and envs.task_name == task
        a, _ = envs.reset(seed=11)
        b, _ = direct.reset(seed=11)
        assert a.shape == (3, batched.OBSERVATION_SIZE) and a.dtype == np.float32
        np.testing.assert_array_equal(a, b)
        actions = np.random.default_rng(0).uniform(-1, 1, (3, 2))
        for _ in range(5):
            a, ra, ta, ua, _ = envs.step(actions)
            b, rb, tb, ub, _ = direct.step(actions)
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(ra, rb)
    finally:
        for e in (envs, default, direct):
            e.close()


def test_make_vec_without_a_batched_task_is_gymnasiums_sync_env():
    envs = gymnasium.make_vec("Brachiation/Ladder-v0", num_envs=2)
    assert type(envs) is gymnasium.vector.SyncVectorEnv and envs.num_envs == 2
    with pytest.raises(gymnasium.error.Error, match="vector entry point"):
        gymnasium.make_vec("Brachiation/Ladder-v0", num_envs=2, vectorization_mode="vector_entry_point")
    envs.close()
