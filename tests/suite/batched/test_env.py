"""brachiation_mj.suite.batched: batched swing_grasp equals the dm_control task transition by transition."""

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from brachiation_mj import suite  # noqa: E402
from brachiation_mj.errors import ParameterError, StateError  # noqa: E402
from brachiation_mj.suite import batched  # noqa: E402
from brachiation_mj.suite import brachiation as B  # noqa: E402


def _flat(ts) -> np.ndarray:
    return np.concatenate([np.ravel(ts.observation[k]) for k, _ in batched.OBSERVATION_LAYOUT])


class Pair:
    """A vector env and the dm_control envs it must reproduce (env i <-> random = seed + i)."""

    def __init__(self, task: str, num_envs: int, seed: int, **task_kwargs):
        self.vec = batched.make(task, num_envs=num_envs, seed=seed, **task_kwargs)
        self.envs = [
            suite.load("brachiation", task, task_kwargs={"random": seed + i, **task_kwargs}) for i in range(num_envs)
        ]
        self.ends: list[str] = []
        self.steps = 0

    def reset(self, seed=None):
        obs, info = self.vec.reset(seed=seed)
        if seed is not None:
            for i, env in enumerate(self.envs):
                env.task.random.seed(seed + i)
        self.last = [env.reset() for env in self.envs]
        for i, ts in enumerate(self.last):
            np.testing.assert_array_equal(obs[i], _flat(ts).astype(np.float32))
        assert obs.dtype == np.float32 and (info["status"] == 0).all()

    def step(self, actions: np.ndarray) -> None:
        obs, rewards, terminated, truncated, info = self.vec.step(actions)
        rejected = self.vec.rejected_touches
        hand_velocity = self.vec.hand_velocity()  # float64, as the task's grasp test reads it
        for i, env in enumerate(self.envs):
            ts = env.step(actions[i])
            self.last[i] = ts
            assert (obs[i] == _flat(ts).astype(np.float32)).all(), (self.steps, i)
            assert (hand_velocity[i] == env.physics.hand_velocity()).all(), (self.steps, i)
            assert rewards[i] == (0.0 if ts.first() else ts.reward), (self.steps, i)
            assert terminated[i] == (ts.last() and ts.discount == 0.0), (self.steps, i)
            assert truncated[i] == (ts.last() and ts.discount == 1.0), (self.steps, i)
            if not ts.first():
                assert batched.STATUSES[info["status"][i]] == env.task.outcome.status
                assert rejected[i] == len(env.task.outcome.rejected_touches)
            if ts.last():
                self.ends.append(env.task.outcome.status)
        self.steps += 1


def test_zero_constant_and_random_actions_match_the_task_over_whole_episodes():
    # env 0: no voltage (the arm falls onto a bar); env 1, 2: saturated drives into the bars;
    # env 3: uniform random actions; 1600 steps cover two full-length episodes and autoresets
    pair = Pair("swing_grasp", num_envs=4, seed=11)
    pair.reset()
    rng = np.random.RandomState(0)
    fixed = np.array([[0.0, 0.0], [1.0, -1.0], [-1.0, 1.0]])
    for _ in range(1600):
        actions = np.vstack([fixed, rng.uniform(-1.2, 1.2, (1, 2))])  # beyond 1: clipped
        pair.step(actions)
    ends = set(pair.ends)
    assert {B.WRONG_BAR, B.OTHER_PART, B.TIME_LIMIT} <= ends, pair.ends
    assert 0 < pair.vec.contact_free_steps < 4 * pair.steps
    assert len(pair.ends) >= 8


def test_exact_task_and_float32_actions_match():
    pair = Pair("swing_grasp_exact", num_envs=2, seed=0, time_limit=0.3)
    pair.reset()
    rng = np.random.RandomState(1)
    for _ in range(400):
        pair.step(rng.uniform(-1, 1, (2, 2)).astype(np.float32))
    assert (
        pair.ends.count(B.TIME_LIMIT) + pair.ends.count(B.WRONG_BAR) + pair.ends.count(B.OTHER_PART)
        == len(pair.ends)
        >= 2
    )


def test_reference_policy_grasps_identically(least_effort):
    from brachiation_mj.suite.reference import ReferencePolicy

    pair = Pair("swing_grasp", num_envs=2, seed=5)
    policies = [ReferencePolicy(env.physics, least_effort.trajectory) for env in pair.envs]
    pair.reset()
    grasps = 0
    while grasps < 4 and pair.steps < 3000:
        actions = np.array([policy(ts) for policy, ts in zip(policies, pair.last)])
        pair.step(actions)
        grasps = pair.ends.count(B.GRASPED)
    assert grasps == 4, pair.ends  # two episodes of each env, all grasped, all equal
    # most steps ran without MuJoCo's contact stage, the approach to the bar with it
    assert 0.5 * 2 * pair.steps < pair.vec.contact_free_steps < 2 * pair.steps


def test_touches_of_bar_target_from_placed_states():
    # hook2's finger dropped onto bar_target (test_grasp's placements): at 1 m/s the touch is
    # rejected as too fast and the episode goes on; at 5 cm/s it is a grasp
    import mujoco

    from tests.suite.test_swing import X, arm_direction, place_hand

    pair = Pair("swing_grasp_exact", num_envs=2, seed=0)
    pair.reset()
    axis = np.array([X, 0.0])
    row = np.empty(pair.vec.state(0).size)
    for i, (offset, speed) in enumerate([(0.0015, -1.0), (0.0012, -0.05)]):
        env = pair.envs[i]
        place_hand(env, axis)
        u, _ = arm_direction(env)
        place_hand(env, axis + offset * u, speed * u)
        mujoco.mj_getState(env.physics.model.ptr, env.physics.data.ptr, row, mujoco.mjtState.mjSTATE_INTEGRATION)
        pair.vec.buffers.state[i] = row
    pair.vec.batch.forward(None, stage=mujoco.mjtStage.mjSTAGE_VEL.value)
    reasons = set()
    for _ in range(60):
        pair.step(np.zeros((2, 2)))
        if pair.vec.rejected_touches[0]:
            reasons |= {t.reason for t in pair.envs[0].task.outcome.rejected_touches}
    assert "too_fast" in reasons and B.GRASPED in pair.ends  # the bounce may touch again


def test_reset_seeds_map_to_the_task_random_state():
    pair = Pair("swing_grasp", num_envs=3, seed=2)
    pair.reset()  # random = 2, 3, 4
    pair.reset()  # each env's second draw
    pair.reset(seed=100)  # reseeded: 100, 101, 102
    obs, _ = pair.vec.reset(seed=[7, 7, 9])
    assert (obs[0] == obs[1]).all() and not (obs[0] == obs[2]).all()
    # a masked reset draws only for the envs it resets
    before = pair.vec.step(np.zeros((3, 2)))[0]
    obs, _ = pair.vec.reset(options={"reset_mask": np.array([False, True, False])})
    assert (obs[[0, 2]] == before[[0, 2]]).all() and obs[1, 13] == 1.5
    assert not (obs[1] == before[1]).all()
    other = batched.make("swing_grasp", num_envs=3, seed=2)
    again = batched.make("swing_grasp", num_envs=3, seed=2)
    np.testing.assert_array_equal(other.reset()[0], again.reset()[0])


def test_divergence_restores_the_state_and_terminates():
    pair = Pair("swing_grasp", num_envs=2, seed=3)
    pair.reset()
    pair.step(np.zeros((2, 2)))
    pair.envs[1].physics.data.qvel[:] = 1e9  # rad/s: the next step overflows
    pair.vec.buffers.qvel[1] = 1e9
    obs, _, terminated, _, info = pair.vec.step(np.zeros((2, 2)))
    ts = pair.envs[1].step(np.zeros(2))
    assert pair.envs[1].task.outcome.status == B.DIVERGED
    assert terminated.tolist() == [False, True] and batched.STATUSES[info["status"][1]] == B.DIVERGED
    np.testing.assert_array_equal(obs[1], _flat(ts).astype(np.float32))
    assert pair.vec.divergence_messages[1] == pair.envs[1].task.outcome.message
    obs, rewards, terminated, truncated, _ = pair.vec.step(np.zeros((2, 2)))  # autoreset of env 1
    assert rewards[1] == 0.0 and not terminated[1] and not truncated[1] and obs[1, 13] == 1.5


def test_divergence_twice_with_a_control_restores_whole_states():
    # A diverging step ends in MuJoCo's mj_resetData, which also clears ctrl: the restored
    # state is the whole row from before the step, as dm_control's Physics restores it (the
    # action 0.7 leaves ctrl nonzero there). The same env diverges again in its next episode
    # and is detected again: its warning counters start from 0 at every reset, as the task's.
    import mujoco

    pair = Pair("swing_grasp", num_envs=2, seed=4)
    pair.reset()
    action = np.full((2, 2), 0.7)
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    for episode in range(2):
        pair.step(action)
        pair.envs[1].physics.data.qvel[:] = 1e9  # rad/s: the next step overflows
        pair.vec.buffers.qvel[1] = 1e9
        pair.step(action)
        physics = pair.envs[1].physics
        assert pair.envs[1].task.outcome.status == B.DIVERGED
        assert batched.STATUSES[pair.vec.buffers.status[1]] == B.DIVERGED, episode
        row = np.empty(mujoco.mj_stateSize(physics.model.ptr, spec))
        mujoco.mj_getState(physics.model.ptr, physics.data.ptr, row, spec)
        np.testing.assert_array_equal(pair.vec.state(1), row)
        assert (pair.vec.buffers.ctrl[1] != 0.0).all()
        pair.step(action)  # the autoreset of env 1 (dm_control: the step after LAST resets)
    assert pair.ends == [B.DIVERGED, B.DIVERGED]


def test_spaces_metadata_and_layout():
    env = batched.make("swing_grasp", num_envs=3, seed=0)
    assert isinstance(env, gymnasium.vector.VectorEnv) and env.num_envs == 3
    assert env.metadata["autoreset_mode"] == gymnasium.vector.AutoresetMode.NEXT_STEP
    assert env.single_action_space == gymnasium.spaces.Box(-1, 1, (2,), np.float32)
    assert env.action_space.shape == (3, 2) and env.action_space.dtype == np.float32
    assert env.observation_space.shape == (3, 14) and env.observation_space.dtype == np.float32
    task_obs = suite.load("brachiation", "swing_grasp").observation_spec()
    assert [(k, int(np.prod(s.shape))) for k, s in task_obs.items()] == list(batched.OBSERVATION_LAYOUT)
    obs, _ = env.reset()
    assert obs.shape == (3, 14) and env.observation_space.contains(obs)
    obs2, *_ = env.step(env.action_space.sample())
    assert obs2.shape == (3, 14)
    # one step of 2 ms: the time remaining drops by DT
    assert obs2[0, 13] == np.float32(1.5 - 0.002)


def test_bad_input_raises_parameter_errors():
    with pytest.raises(ParameterError, match="num_envs"):
        batched.make("swing_grasp", num_envs=0)
    with pytest.raises(ParameterError, match="task"):
        batched.make("swing_nothing", num_envs=2)
    with pytest.raises(ParameterError, match="seed"):
        batched.make("swing_grasp", num_envs=2, seed=1.5)
    with pytest.raises(ParameterError, match="seed"):
        batched.make("swing_grasp", num_envs=2, seed=-1)
    with pytest.raises(ParameterError, match="angle_noise"):
        batched.make("swing_grasp_exact", num_envs=2, angle_noise=0.1)
    with pytest.raises(ParameterError, match="capture_radius"):
        batched.make("swing_grasp", num_envs=2, capture_radius=-1.0)
    # task options the batched env does not play are refused, not dropped
    with pytest.raises(ParameterError, match="max_attempts=3 is not supported"):
        batched.make("swing_grasp", num_envs=2, max_attempts=3)
    with pytest.raises(ParameterError, match="params='robot.toml' is not supported"):
        batched.make("swing_grasp_exact", num_envs=2, params="robot.toml")
    with pytest.raises(ParameterError, match="randomize='realistic' is not supported"):
        batched.make("swing_grasp", num_envs=2, randomize="realistic")
    env = batched.make("swing_grasp", num_envs=3, seed=0)
    with pytest.raises(StateError, match="reset"):
        env.step(np.zeros((3, 2)))
    env.reset()
    with pytest.raises(ParameterError, match=r"shape \(3, 2\)"):
        env.step(np.zeros((2, 2)))
    with pytest.raises(ParameterError, match=r"shape \(3, 2\)"):
        env.step(np.zeros(6))
    actions = np.zeros((3, 2))
    actions[2, 1] = np.nan
    with pytest.raises(ParameterError, match="env 2"):
        env.step(actions)
    with pytest.raises(ParameterError, match="seed"):
        env.reset(seed="a")
    with pytest.raises(ParameterError, match="seed"):
        env.reset(seed=[1, 2])
    with pytest.raises(ParameterError, match="reset_mask"):
        env.reset(options={"reset_mask": [1, 0, 1]})
    with pytest.raises(ParameterError, match="options"):
        env.reset(options={"mask": None})
    env.close()
    with pytest.raises(StateError, match="closed"):
        env.step(np.zeros((3, 2)))


class _BoundRig:
    """The batch model, its contact-free bound, a data stepped with contacts and one stepped
    without them (on a copy of the model with the bound's stages off)."""

    def __init__(self):
        import mujoco

        from brachiation_mj.suite.batched.contact_bound import ContactFreeSteps
        from brachiation_mj.suite.batched.model import batch_model

        self.model = batch_model()
        link2 = np.array([self.model.geom(n).id for n in ("hook2", "arm2_collision")])
        self.bound = ContactFreeSteps(self.model, link2)
        self.with_contacts, self.without = mujoco.MjData(self.model), mujoco.MjData(self.model)
        self.free_model = batch_model()
        self.free_model.opt.disableflags |= int(self.bound.FLAGS)

    def place(self, q, qd, ctrl=None) -> None:
        """Both datas at (q, qd) with ``ctrl`` (None: zero); the one with contacts forwarded."""
        import mujoco

        for d in (self.with_contacts, self.without):
            mujoco.mj_resetData(self.model, d)
            d.qpos[:], d.qvel[:] = q, qd
            if ctrl is not None:
                d.ctrl[:] = ctrl
        mujoco.mj_forward(self.model, self.with_contacts)

    def state(self) -> tuple:
        """The bound's arguments for the data with contacts (a batch of one, not grasped)."""
        d = self.with_contacts
        return d.geom_xpos[None], d.geom_xmat[None], d.qvel[None], np.array([False])

    def assert_same_without_contacts(self) -> None:
        """The step with contacts found none and equals the step without them bit for bit."""
        assert self.with_contacts.ncon == 0
        np.testing.assert_array_equal(self.with_contacts.qpos, self.without.qpos)
        np.testing.assert_array_equal(self.with_contacts.qvel, self.without.qvel)


def test_contact_free_bound_is_conservative():
    # Random postures and velocities up to 10 rad/s: wherever the bound says "far", a step with
    # contacts equals the step without them bit for bit, and nothing touches a bar at its end.
    import mujoco

    rig = _BoundRig()
    rng = np.random.RandomState(0)
    far_count = near_touching = 0
    for _ in range(600):
        rig.place(rng.uniform(-np.pi, np.pi, 3), rng.uniform(-10.0, 10.0, 3))
        far = rig.bound.far(*rig.state())[0]
        mujoco.mj_step(rig.model, rig.with_contacts)
        mujoco.mj_step1(rig.model, rig.with_contacts)
        if far:
            far_count += 1
            mujoco.mj_step(rig.free_model, rig.without)
            rig.assert_same_without_contacts()
        elif rig.with_contacts.ncon:
            near_touching += 1
    assert 100 < far_count < 600 and near_touching > 10, (far_count, near_touching)


def test_multi_step_contact_free_bound_is_conservative():
    # Random postures, velocities up to 10 rad/s and drives up to the full supply: through
    # every step that clear_steps covers (while the joint accelerations stay within QDD_MAX,
    # as the env checks after each step), a step with contacts equals the step without them
    # bit for bit and finds no contact at its end.
    import mujoco

    rig = _BoundRig()
    bound, model = rig.bound, rig.model
    rng = np.random.RandomState(1)
    covered = long_horizons = exceeded = 0
    dv_max = bound.h * bound.QDD_MAX
    for _ in range(400):
        q, qd = rng.uniform(-np.pi, np.pi, 3), rng.uniform(-10.0, 10.0, 3)
        rig.place(q, qd, rng.uniform(-1.0, 1.0, 2) * model.actuator_ctrlrange[:, 1])
        k = int(bound.clear_steps(*rig.state())[0])
        assert 0 <= k <= bound.MAX_STEPS
        assert (k > 0) == bound.far(*rig.state())[0]
        long_horizons += k >= 4
        for _ in range(k):
            before = rig.with_contacts.qvel[bound.dofs].copy()
            mujoco.mj_step(model, rig.with_contacts)
            mujoco.mj_step(rig.free_model, rig.without)
            if (np.abs(rig.with_contacts.qvel[bound.dofs] - before) > dv_max).any():
                exceeded += 1
                break  # the env steps this one again with contacts and computes a new bound
            mujoco.mj_step1(model, rig.with_contacts)
            rig.assert_same_without_contacts()
            covered += 1
    # seed 1: 85 bounds of 4 steps or more, 743 covered steps, 2 cut short by an acceleration
    assert long_horizons > 60 and covered > 600 and exceeded < 10, (long_horizons, covered, exceeded)


def test_profiler_off_only_inside_the_context():
    # The bindings' clock (mjcb_time) is off inside the context, nested too, and back after;
    # the physics is the same either way.
    import mujoco

    from brachiation_mj.suite.batched.model import batch_model
    from brachiation_mj.suite.batched.profiler import PROFILER_OFF

    assert PROFILER_OFF.available
    model = batch_model()
    on, off = mujoco.MjData(model), mujoco.MjData(model)
    for d in (on, off):
        mujoco.mj_resetDataKeyframe(model, d, 0)
        d.ctrl[:] = [6.0, -6.0]
    step_timer = mujoco.mjtTimer.mjTIMER_STEP
    with PROFILER_OFF:
        with PROFILER_OFF:
            mujoco.mj_step(model, off, 20)
        mujoco.mj_step(model, off, 20)
    assert off.timer[step_timer].number == 40 and off.timer[step_timer].duration == 0.0
    mujoco.mj_step(model, on, 40)
    assert on.timer[step_timer].duration > 0.0  # the clock is back
    np.testing.assert_array_equal(on.qpos, off.qpos)
    np.testing.assert_array_equal(on.qvel, off.qvel)


def _kernel():
    """The kernel module, its library built with the package (pip install -e . or a wheel)."""
    from brachiation_mj.suite.batched import kernel

    assert kernel.available(), kernel.unavailable_reason()
    return kernel


def test_the_installed_package_has_its_built_kernel():
    # the kernel is an extension module built at install, beside kernel.py, loaded from there
    # with ctypes: no compiler at run time, built from the kernel.c beside it (its SHA-256
    # compiled in), and a make() that runs it by default
    import hashlib
    import importlib.util
    from pathlib import Path

    vk = _kernel()
    spec = importlib.util.find_spec(vk.EXTENSION)
    assert spec is not None and spec.origin is not None
    assert Path(spec.origin).parent == Path(vk.__file__).parent
    assert vk.library().vk_source_sha256().decode() == hashlib.sha256(vk.SOURCE.read_bytes()).hexdigest()
    env = batched.make("swing_grasp", num_envs=2, seed=0)
    assert env.backend == "c" and env.kernel is not None
    assert batched.make("swing_grasp", num_envs=2, seed=0, use_kernel=True).backend == "c"


def test_c_bound_equals_the_numpy_bound():
    # the C kernel's clear_steps (kernel.c) against ContactFreeSteps.clear_steps on 256
    # random states (postures, velocities up to 6 rad/s, a third with the hand open, one NaN),
    # for all envs and for a subset in arbitrary order
    _kernel()
    env = batched.make("swing_grasp", num_envs=256, seed=3)
    env.reset(seed=3)
    bf = env.buffers
    rng = np.random.RandomState(5)
    bf.qpos[:] = rng.uniform(-np.pi, np.pi, bf.qpos.shape)
    bf.qvel[:] = rng.uniform(-6.0, 6.0, bf.qvel.shape)
    bf.hand_open[:] = rng.uniform(size=256) < 1 / 3
    env.batch.forward(stage=mujoco_stage_vel())
    bf.qvel[7, 0] = np.nan  # after the forward pass, which would reset a NaN state
    cf, k = env.bound, env.kernel
    want = cf.clear_steps(bf.geom_xpos, bf.geom_xmat, bf.qvel, bf.hand_open)
    np.testing.assert_array_equal(k.clear_steps(), want)
    ids = rng.permutation(256)[:40]
    np.testing.assert_array_equal(
        k.clear_steps(ids), cf.clear_steps(bf.geom_xpos, bf.geom_xmat, bf.qvel, bf.hand_open, ids)
    )
    # the states cover every case: near a bar (0), short and the longest horizons, the NaN state
    assert want[7] == 0 and (want == 0).sum() > 10 and (want >= 4).sum() > 20, np.bincount(want)
    assert want.max() <= cf.MAX_STEPS


def mujoco_stage_vel() -> int:
    import mujoco

    return mujoco.mjtStage.mjSTAGE_VEL.value


@pytest.mark.parametrize(
    "task, qdd_max, min_redone",
    [
        ("swing_grasp", 300.0, 1000),  # the acceleration check fails often: the redo path in both
        ("swing_grasp", None, 0),  # the bound as the env runs it
        ("swing_grasp_rl", None, 0),  # five substeps per action, the shaped reward (numpy's)
    ],
)
def test_c_and_numpy_bookkeeping_give_identical_transitions(monkeypatch, task, qdd_max, min_redone):
    # the same env twice, one with the C kernel and one in numpy, over episodes that end in
    # grasp-free failures, time limits and autoresets: every returned array and every buffer
    # of the episode (state rows, statuses, releases, rejected touches, step counts, bounds)
    # equal after every step
    _kernel()
    from brachiation_mj.suite.batched.contact_bound import ContactFreeSteps

    if qdd_max is not None:
        monkeypatch.setattr(ContactFreeSteps, "QDD_MAX", qdd_max)
    c_env = batched.make(task, num_envs=8, seed=21)
    np_env = batched.make(task, num_envs=8, seed=21, use_kernel=False)
    assert (c_env.backend, np_env.backend) == ("c", "numpy")
    rng = np.random.RandomState(2)
    fixed = np.array([[0.0, 0.0], [1.0, -1.0], [-1.0, 1.0], [0.3, 0.3]])
    for env in (c_env, np_env):
        env.reset(seed=21)
    ended = released = 0
    n_steps = 1600 if task == "swing_grasp" else 400
    for step in range(n_steps):
        actions = np.vstack([fixed, rng.uniform(-1.0, 1.0, (4, 2))])
        out_c, out_np = c_env.step(actions), np_env.step(actions)
        for a, b in zip(out_c[:4], out_np[:4]):
            np.testing.assert_array_equal(a, b, err_msg=f"step {step}")
        np.testing.assert_array_equal(out_c[4]["status"], out_np[4]["status"])
        for name in (
            "state",
            "status",
            "released",
            "release_time",
            "rejected",
            "steps",
            "needs_reset",
            "clear_left",
            "hand_open",
            "contype",
            "conaffinity",
        ):
            np.testing.assert_array_equal(
                getattr(c_env.buffers, name), getattr(np_env.buffers, name), err_msg=f"{name}, step {step}"
            )
        ended += int((out_c[2] | out_c[3]).sum())
        released += int(c_env.buffers.released.sum())
    assert (c_env.contact_free_steps, c_env.redone_steps) == (np_env.contact_free_steps, np_env.redone_steps)
    sub = 5 if task == "swing_grasp_rl" else 1
    assert c_env.redone_steps >= min_redone and c_env.contact_free_steps > 4 * sub * n_steps, (
        c_env.redone_steps,
        c_env.contact_free_steps,
    )
    assert ended >= (30 if task == "swing_grasp" else 8) and released > 0, (ended, released)


def test_c_bound_with_frequent_redos_still_matches_the_task(monkeypatch):
    # the redo path of the C bound (QDD_MAX lowered to 300 rad/s^2) against dm_control itself
    _kernel()
    from brachiation_mj.suite.batched.contact_bound import ContactFreeSteps

    monkeypatch.setattr(ContactFreeSteps, "QDD_MAX", 300.0)
    pair = Pair("swing_grasp", num_envs=3, seed=4)
    assert pair.vec.backend == "c"
    pair.reset()
    rng = np.random.RandomState(9)
    for _ in range(900):
        pair.step(np.vstack([[1.0, -1.0], rng.uniform(-1.0, 1.0, (2, 2))]))
    assert pair.vec.redone_steps > 500 and len(pair.ends) >= 5, (pair.vec.redone_steps, pair.ends)


def test_c_release_test_leaves_the_margin_to_numpy():
    # vk_detect decides the release (hook2_tip farther than the release distance from
    # bar_rear's axis) only outside a 1e-12 relative margin; inside it numpy's exact test
    # decides. With the release distance set to env 3's own distance, env 3 is left to numpy,
    # and every other env is classified as numpy's test classifies it. An env that releases and
    # touches nothing (ncon == 0) is released in C, as _release does: released, its release
    # time, the hand closed with link 2's filters back to the model's, its bound dropped.
    import dataclasses

    from brachiation_mj.suite.batched.env import row_norms

    vk = _kernel()
    env = batched.make("swing_grasp", num_envs=16, seed=5)
    env.reset(seed=5)
    rng = np.random.RandomState(3)
    for _ in range(40):
        env.step(rng.uniform(-1.0, 1.0, (16, 2)))
    bf, lay = env.buffers, env.layout
    assert (bf.status == 0).all() and (bf.ncon == 0).all()
    bf.released[:] = False
    bf.release_time[:] = np.nan
    bf.hand_open[:] = True
    env.set_hand_filters(np.arange(16))
    bf.clear_left[:] = 7
    d = row_norms(bf.xpos[:, lay.rear_body, ::2] - bf.site_xpos[:, lay.hand_site, ::2])
    layout = dataclasses.replace(lay, release_distance_m=float(d[3]))
    k = vk.VectorKernel(bf, layout, env.bound, env.computed_hand_velocity)
    diverged, touching, release, ambiguous, late = k.detect(None)
    assert diverged.size == 0 and touching.size == 0 and not late
    assert ambiguous.tolist() == [3], (ambiguous, d)
    assert release.size == 0  # no contacts: every release done in C
    want = d > d[3]
    np.testing.assert_array_equal(bf.released, want)
    np.testing.assert_array_equal(bf.release_time[want], bf.time[want])
    assert np.isnan(bf.release_time[~want]).all()
    np.testing.assert_array_equal(bf.hand_open, ~want)
    np.testing.assert_array_equal(bf.clear_left, np.where(want, 0, 7))
    link2 = lay.link2_geoms
    shape = (int(want.sum()), len(link2))
    np.testing.assert_array_equal(bf.contype[want][:, link2], np.broadcast_to(lay.link2_closed_contype, shape))
    np.testing.assert_array_equal(bf.conaffinity[want][:, link2], np.broadcast_to(lay.link2_closed_conaffinity, shape))
    assert (bf.contype[~want][:, link2] == 0).all() and (bf.conaffinity[~want][:, link2] == 0).all()
    assert (lay.link2_closed_contype > 0).all()
    assert len(set(np.round(d, 3))) > 8  # the envs are spread out, on both sides of env 3
    assert 3 < want.sum() < 15


def test_c_observation_equals_numpy_observation():
    # the kernel's observation (libm sin and cos, used only where they equal numpy's on
    # 400,000 angles) against the numpy observe, float64 buffer and float32 result, on
    # 256 random states
    vk = _kernel()
    env = batched.make("swing_grasp", num_envs=256, seed=8)
    env.reset(seed=8)
    assert env.kernel.observes == vk.trig_matches_numpy()
    if not env.kernel.observes:
        pytest.skip("this C library's sin/cos differ from numpy's: the env observes in numpy")
    bf = env.buffers
    rng = np.random.RandomState(4)
    bf.qpos[:] = rng.uniform(-6.0, 6.0, bf.qpos.shape)
    bf.qvel[:] = rng.uniform(-20.0, 20.0, bf.qvel.shape)
    bf.time[:] = rng.uniform(0.0, 1.5, 256)
    env.batch.forward(stage=mujoco_stage_vel())
    want = env.observe()
    want64 = bf.obs64.copy()
    bf.obs64[:] = np.nan
    got = env.kernel.observe()
    np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(bf.obs64, want64)
    assert got.dtype == np.float32 and np.abs(want64[:, 6:9]).max() > 10.0


def test_c_reward_equals_numpy_reward():
    # the kernel's reward exponent (C pow of numpy's distances), exponentiated by numpy,
    # against the numpy rewards: bit for bit on 256 random observations, with envs grasped
    # (1), at distance 0 (1) and NaN (NaN)
    from brachiation_mj.suite.batched.env import row_norms

    _kernel()
    env = batched.make("swing_grasp", num_envs=256, seed=9)
    env.reset(seed=9)
    assert env.kernel.rewards == env.kernel.observes
    if not env.kernel.rewards:
        pytest.skip("this C library's sin/cos differ from numpy's: the env's reward stays in numpy")
    bf = env.buffers
    rng = np.random.RandomState(5)
    bf.obs64[:] = rng.uniform(-0.6, 0.6, bf.obs64.shape)
    bf.obs64[:64, 9:11] *= 1e-3  # near the bar: rewards near 1
    bf.obs64[7, 9:11] = 0.0
    bf.obs64[8, 9] = np.nan
    bf.status[[3, 8, 200]] = batched.STATUSES.index("grasped")
    want = env.rewards()
    got = np.exp(env.kernel.reward_arg(row_norms(bf.obs64[:, 9:11])))
    np.testing.assert_array_equal(got, want)
    assert got[3] == got[7] == got[8] == 1.0
    bf.status[8] = 0
    assert np.isnan(np.exp(env.kernel.reward_arg(row_norms(bf.obs64[:, 9:11])))[8]) and np.isnan(env.rewards()[8])
    assert 0.0 < want.min() and (want > 0.999).sum() >= 60


def test_reset_without_reset_context_gives_dm_control_states():
    # a reset runs initialize_episode after mj_resetData alone (dm_control's reset_context
    # adds two mj_forward calls, which write no integration state): the state rows equal those
    # of the task reset through reset_context, for 40 seeds, with the hand left open or closed
    import mujoco

    env = batched.make("swing_grasp", num_envs=4, seed=11, angle_noise=0.05, velocity_noise=0.2)
    env.reset(seed=11)
    want_task = suite.load(
        "brachiation", "swing_grasp", task_kwargs={"random": 0, "angle_noise": 0.05, "velocity_noise": 0.2}
    )
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    bf = env.buffers
    row = np.empty(bf.state.shape[1])
    for k in range(40):
        i = k % 4
        bf.hand_open[i] = bool(k % 3)
        seeds = [0] * 4
        seeds[i] = 100 + k
        env.reset(seed=seeds, options={"reset_mask": np.arange(4) == i})
        task, physics = want_task.task, want_task.physics
        task.random.seed(100 + k)
        if k % 3:
            physics.hand2.open()
        else:
            physics.hand2.close()
        with physics.reset_context():
            task.initialize_episode(physics)
        mujoco.mj_getState(physics.model.ptr, physics.data.ptr, row, spec)
        np.testing.assert_array_equal(bf.state[i], row, err_msg=f"reset {k}")
        assert bf.hand_open[i] == physics.hand2.is_open
    assert len({tuple(r) for r in bf.state}) == 4


def test_hand_velocity_from_the_position_stage_equals_the_sensor():
    # HandVelocity (cdof * qvel summed as mj_comVel does, moved to the site) against the
    # framelinvel sensor (mj_objectVelocity after the velocity stage): bit for bit on 20,000
    # random states of the batch, as the env's load-time check found on 2,000; the env then
    # stops its steps at the position stage and reads the computed velocity
    import mujoco

    from brachiation_mj.suite.batched.hand_velocity import HandVelocity
    from brachiation_mj.suite.batched.model import batch_model

    env = batched.make("swing_grasp", num_envs=20_000, seed=0, nthread=1)
    assert env.hand_velocity_source == "computed"
    assert env.layout.step_stage == mujoco.mjtStage.mjSTAGE_POS.value
    bf = env.buffers
    rng = np.random.RandomState(6)
    bf.qpos[:] = rng.uniform(-8.0, 8.0, bf.qpos.shape)
    bf.qvel[:] = rng.uniform(-40.0, 40.0, bf.qvel.shape)
    env.batch.forward(stage=mujoco.mjtStage.mjSTAGE_VEL.value)
    sensor = bf.sensordata[:, env.layout.hand_velocity_cols]
    got = HandVelocity(batch_model()).compute(bf.cdof, bf.qvel, bf.site_xpos, bf.subtree_com)
    np.testing.assert_array_equal(got, sensor)
    np.testing.assert_array_equal(env.hand_velocity(), sensor)
    assert np.abs(got).max() > 10.0 and len(np.unique(got[:, 0])) > 19_000


def test_hand_velocity_from_the_sensor_where_the_check_fails(monkeypatch):
    # where the computed velocity is not the sensor's (another MuJoCo build), the env steps
    # through the velocity stage and reads the sensor: the same transitions as dm_control
    import mujoco

    from brachiation_mj.suite.batched import env as env_module

    monkeypatch.setattr(env_module, "hand_velocity_exact", lambda model: False)
    pair = Pair("swing_grasp", 4, seed=21)
    assert pair.vec.hand_velocity_source == "sensor"
    assert pair.vec.layout.step_stage == mujoco.mjtStage.mjSTAGE_VEL.value
    pair.reset(seed=21)
    rng = np.random.RandomState(2)
    for _ in range(300):
        pair.step(rng.uniform(-1.0, 1.0, (4, 2)))


def test_without_the_built_kernel_the_numpy_path_matches_the_task(monkeypatch):
    # a source checkout without a build: make() steps in numpy, says so, and gives the task's
    # transitions (Pair compares each against dm_control) through falls onto the bars and
    # autoresets; use_kernel=True refuses to run without the kernel
    from brachiation_mj.suite.batched import kernel

    monkeypatch.setattr(kernel, "available", lambda: False)
    monkeypatch.setattr(kernel, "unavailable_reason", lambda: "not built (test)")
    with pytest.raises(StateError, match="not built"):
        batched.make("swing_grasp", num_envs=3, seed=2, use_kernel=True)
    pair = Pair("swing_grasp", num_envs=3, seed=2)
    assert pair.vec.backend == "numpy" and pair.vec.kernel is None
    pair.reset()
    fixed = np.array([[0.0, 0.0], [1.0, -1.0], [-1.0, 1.0]])
    for _ in range(800):
        pair.step(fixed)
    assert {B.WRONG_BAR, B.OTHER_PART} <= set(pair.ends) and len(pair.ends) >= 3, pair.ends
    assert 0 < pair.vec.contact_free_steps < 3 * pair.steps


def test_reset_after_close_is_a_state_error_and_a_seed_seeds_np_random():
    """As step after close; and reset(seed=s) sets np_random_seed, as gymnasium's VectorEnv does."""
    envs = batched.make("swing_grasp", num_envs=2, seed=0)
    envs.reset(seed=7)
    assert envs.np_random_seed == 7
    envs.close()
    with pytest.raises(StateError, match="the environment is closed"):
        envs.reset()
