"""A trained swing policy scored by the protocol: its observation, its episodes, bad runs."""

import json
import shutil

import numpy as np
import pytest

from brachiation_mj.errors import ParameterError
from brachiation_mj.studies.realaigym import policy as pol
from brachiation_mj.studies.realaigym import protocol as pr
from tests.rl.test_training import sb3, tiny_run  # noqa: F401, F811 (fixtures)


@pytest.fixture(scope="module")
def plan():
    from brachiation_mj.planning import plan_cache

    return plan_cache.plan("auto").trajectory


def test_the_policy_sees_the_swing_tasks_observation():
    from brachiation_mj.rl.envs import flat_observation
    from brachiation_mj.studies.realaigym import episode as ep

    env = ep.environment(pr.TIME_LIMIT_S)
    env.task.reseed(0)
    ts = env.reset()
    ph = env.physics
    for _ in range(200):
        obs = pol.swing_observation(ph.time(), ph.angles(), ph.velocities(), pr.TIME_LIMIT_S)
        np.testing.assert_allclose(obs, flat_observation(ts.observation), rtol=0, atol=2e-6)
        ts = env.step(np.array([0.3, -0.2]))


def test_a_run_directory_is_scored_beside_the_controllers(tiny_run, plan):  # noqa: F811
    run_dir = str(tiny_run[0])
    cfg = pr.Config(controllers=("tvlqr",), criteria=("delay",), levels=2, workers=0, policy=run_dir)
    assert cfg.controllers == ("tvlqr", pol.POLICY)
    res = pr.run(plan, cfg)
    recs = [r for r in res.records if r.controller == pol.POLICY]
    assert len(recs) == 2 and all(r.status != "running" for r in recs)
    assert 0.0 <= res.scores(pol.POLICY)["delay"] <= 1.0
    assert res.to_dict()["policy"] == run_dir
    again = pr.run(plan, pr.Config(controllers=(), criteria=("delay",), levels=2, workers=0, policy=run_dir))
    assert again.config.controllers == (pol.POLICY,)
    assert [r for r in again.records] == recs  # seeded: the same episodes


def test_the_policy_acts_once_per_control_step_of_its_task(tiny_run):  # noqa: F811
    ctrl = pol.PolicyController(tiny_run[0], pr.TIME_LIMIT_S)
    assert ctrl.control_timestep_s == pytest.approx(0.01)
    q, qd = np.array([-0.4, -2.7, 0.4]), np.zeros(3)
    v0 = ctrl.voltage(0.0, q, qd)
    assert np.array_equal(ctrl.voltage(0.004, q + 0.3, qd + 1.0), v0)  # held within the 10 ms step
    assert np.all(np.abs(v0) <= ctrl.motor.rated_voltage)


def test_a_policy_of_another_observation_space_is_refused(tiny_run, tmp_path):  # noqa: F811
    bad = tmp_path / "ladder_run"
    shutil.copytree(tiny_run[0], bad)
    config = json.loads((bad / "config.json").read_text())
    config |= {"kind": "ladder", "task": "ladder", "task_kwargs": {"bars": 3}, "normalizer": None}
    (bad / "config.json").write_text(json.dumps(config))
    with pytest.raises(ParameterError, match="observations"):
        pol.PolicyController(bad, pr.TIME_LIMIT_S)
    with pytest.raises(ParameterError, match="run directory not found"):
        pr.Config(policy=str(tmp_path / "missing"))
