"""The lean episode loop (studies.lean) against dm_control's loop: the same episodes, bit for bit."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from brachiation_mj import suite
from brachiation_mj.control.choice import make
from brachiation_mj.sim import scenario as sc
from brachiation_mj.sim.sensing import SensedPolicy
from brachiation_mj.studies import lean
from brachiation_mj.studies import robustness as rb


@pytest.fixture(scope="module")
def traj(least_effort):
    return least_effort.trajectory


def _final(env) -> tuple:
    d = env.physics.data
    return (float(d.time), d.qpos.tobytes(), d.qvel.tobytes(), d.ctrl.tobytes(), env.task.outcome)


def _both(traj, controller: str, scenario: sc.Scenario, seed: int, **sensing):
    """(reference, lean): the final time, state, control and outcome of episode ``seed``."""
    env = rb.new_env(rb.task_scenario(scenario), seed)
    policy = rb.sensed_policy(env, make(controller, traj), scenario, sensing)
    out = []
    for fast in (False, True):
        env.task.reseed(seed)
        ts = env.reset()
        if fast:
            lean.run(env, lean.lean_policy(policy))
        else:
            while not ts.last():
                ts = env.step(policy(ts))
        out.append(_final(env))
        env.task.restore_model(env.physics)
    return out


@pytest.mark.parametrize(
    "controller, scenario, seed, sensing",
    [
        ("pd", sc.REALISTIC, 1024, {}),  # the PD's first realistic failure of seed 1000's run
        ("tvlqr", sc.REALISTIC, 1024, {}),
        # a delay of 1.5 control steps (mixed commands), raw velocity differences, coarse encoders
        ("tvlqr", dataclasses.replace(sc.REALISTIC, delay=0.003, encoder=500), 7, {"plan_relative": False}),
        ("pd", dataclasses.replace(sc.REALISTIC, encoder=0, delay=0.0), 3, {}),  # the true state
    ],
)
def test_lean_loop_ends_in_the_reference_state(traj, controller, scenario, seed, sensing):
    """Same step count, state, last command and outcome as dm_control's loop (bytes equal)."""
    ref, fast = _both(traj, controller, scenario, seed, **sensing)
    assert fast == ref
    if (controller, seed) == ("pd", 1024):
        assert ref[-1].status == "time_limit" and ref[0] == pytest.approx(1.5, abs=1e-9)
    else:
        assert ref[-1].status == "grasped" and 0.5 < ref[0] < 0.8


def test_lean_chunk_equals_reference_chunk(traj):
    """run_chunk's lean default against fast=False (the reference loop) on seed 1000's
    episodes 22-25 (episode 24 is the PD's first realistic failure, time_limit)."""
    items = [(k, 1000 + k) for k in range(22, 26)]
    for name in ("pd", "tvlqr"):
        unit = (traj, name, sc.REALISTIC, items, {})
        fast, ref = rb.run_chunk(unit), rb.run_chunk(unit, fast=False)
        assert fast == ref  # every field: status, times, speeds, distance, message, draw
        assert [e.status for e in fast if not e.grasped] == (["time_limit"] if name == "pd" else [])
    assert rb.replay(traj, "pd", sc.REALISTIC, seed=1000, index=24, episodes=1000).status == "time_limit"


def test_no_lean_form_for_other_controllers(traj):
    class Held:
        motor = make("pd", traj).motor

        def reset(self):
            pass

        def voltage(self, t, q, qd):
            return np.zeros(2)

    env = suite.load("brachiation", "swing_grasp", task_kwargs={"random": 0})
    assert lean.lean_policy(SensedPolicy(env.physics, Held())) is None
    assert lean.supported(env)
    coarse = suite.load("brachiation", "swing_grasp", task_kwargs={"random": 0}, environment_kwargs={"n_sub_steps": 2})
    assert not lean.supported(coarse)


def test_a_mujoco_warning_hands_the_episode_to_the_reference_loop(traj, monkeypatch):
    """lean.run stops at a MuJoCo warning (a diverging step: here a corrupted velocity) and
    returns False; the study then plays that episode with dm_control's loop."""
    env = suite.load("brachiation", "swing_grasp", task_kwargs={"random": 4})
    fast = lean.lean_policy(SensedPolicy(env.physics, make("pd", traj)))
    calls = []

    class Corrupting:
        def reset(self):
            fast.reset()

        def __call__(self, t, q, qd):
            calls.append(t)
            if len(calls) == 20:
                env.physics.data.qvel[0] = 1e300  # MuJoCo: "bad qacc", the step is undone
            return fast(t, q, qd)

    env.reset()
    assert lean.run(env, Corrupting()) is False and len(calls) == 20
    assert env.task.outcome.status == "running"

    unit = (traj, "tvlqr", sc.REALISTIC, [(0, 1000)], {})
    ref = rb.run_chunk(unit, fast=False)
    played = []

    def refusing(env, policy):
        played.append(env.physics.data.time)
        return False

    monkeypatch.setattr(lean, "run", refusing)
    assert rb.run_chunk(unit) == ref and played == [0.0]
