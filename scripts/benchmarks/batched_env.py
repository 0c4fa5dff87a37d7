"""Batched stepping: brachiation_mj.suite.batched at B = 256 vs the dm_control task's env.step.

Both run swing_grasp in the same process with seeded uniform random actions in [-1, 1] (one
2 ms control step per action), episodes resetting when they end (the vector env's autoreset,
``env.reset()`` for dm_control). The vector env's figure counts environment steps: B per
``step`` call. Goals: >= 200,000 environment steps/s at B = 256 on the project's
2-core machine, and >= 8x the dm_control env.step rate measured in the same run. The
machine's 1-minute load average is reported with each row: on a shared machine every
figure is a lower bound. The vector env is timed with 1 thread and with one per CPU,
interleaved, and the faster is the figure (on a loaded machine a second thread can lose).

The machine's speed drifts (by up to 1.7x from one second to the next on the project's
machine, CPU time as much as wall time: no steal), so the speed-up is measured interleaved:
slices of about 0.2 s of the vector env (its faster thread count: 100 steps of B = 256) and
of the dm_control env.step (3,000 steps) alternate, 30 of each, and the speed-up is the ratio
of their total rates (each side sees the same mix of fast and slow moments); the ratios of six
groups of five slices show its spread. (Slices of 40 ms cost the vector env about 15 %: its
thread pool and caches start cold after each dm_control slice.) The rate row is the best
vector repeat against the best dm_control repeat.

Two physics ceilings are measured in the same run, with the same B, threads and start
states and zero control, without any task logic (info rows):

* ``mujoco.rollout`` of the task's model as MuJoCo ships it (contacts on, the Python
  bindings' profiler clock on): what stock MuJoCo does with this model;
* the vector env's own ``Batch`` stepping alone (its model, contact stages off as for the
  env's contact-free steps, profiler off, the stages the env computes at each new state: the
  position stage where its hand velocity is computed from it, else positions and velocities):
  the most the env could reach with its rules costing nothing; on 1 thread also with
  the profiler on, with the contact stages on, and with the implicitfast integrator (a
  different model, for comparison only), to show what each choice is worth.
"""

from __future__ import annotations

import os
import time

import mujoco
import mujoco.batch
import numpy as np
from mujoco import rollout

from brachiation_mj import suite
from brachiation_mj.suite import batched
from brachiation_mj.suite.batched.contact_bound import ContactFreeSteps
from brachiation_mj.suite.batched.model import batch_model
from brachiation_mj.suite.batched.profiler import PROFILER_OFF

NUM_ENVS = 256
GOAL_RATE = 200_000.0  # environment steps per second
GOAL_RATIO = 8.0
_STAGE_VEL = mujoco.mjtStage.mjSTAGE_VEL.value


def _dm_control_rate(n_steps: int, repeats: int, profiler: bool = True) -> float:
    env = suite.load("brachiation", "swing_grasp", task_kwargs={"random": 0})
    actions = np.random.RandomState(0).uniform(-1.0, 1.0, size=(n_steps, 2))
    best = 0.0
    for _ in range(repeats):
        env.reset()
        start = time.perf_counter()
        if profiler:
            for a in actions:
                if env.step(a).last():
                    env.reset()
        else:
            with PROFILER_OFF:
                for a in actions:
                    if env.step(a).last():
                        env.reset()
        best = max(best, n_steps / (time.perf_counter() - start))
    return best


def _vector_rate(env, n_calls: int, repeats: int) -> tuple[float, float]:
    """Best env steps per second of wall time, and per second of the process's CPU time."""
    actions = np.random.RandomState(0).uniform(-1.0, 1.0, size=(n_calls, env.num_envs, 2))
    best = best_cpu = 0.0
    for _ in range(repeats):
        env.reset(seed=0)
        start, cpu = time.perf_counter(), time.process_time()
        for a in actions:
            env.step(a)
        n = n_calls * env.num_envs
        best = max(best, n / (time.perf_counter() - start))
        best_cpu = max(best_cpu, n / (time.process_time() - cpu))
    return best, best_cpu


def _interleaved_ratio(env, slices: int, calls: int, dm_steps: int, groups: int = 6) -> tuple[float, list[float]]:
    """The vector env's rate over the dm_control env.step's, timed in alternating slices
    (``calls`` vector steps, then ``dm_steps`` dm_control steps, ``slices`` times): the ratio of
    the totals, and that of each of ``groups`` consecutive runs of slices."""
    dm = suite.load("brachiation", "swing_grasp", task_kwargs={"random": 0})
    rng = np.random.RandomState(0)
    vec_actions = rng.uniform(-1.0, 1.0, size=(calls, env.num_envs, 2))
    dm_actions = rng.uniform(-1.0, 1.0, size=(dm_steps, 2))
    env.reset(seed=0)
    dm.reset()
    t_vec, t_dm = np.zeros(slices), np.zeros(slices)
    for k in range(slices):
        start = time.perf_counter()
        for a in vec_actions:
            env.step(a)
        t_vec[k] = time.perf_counter() - start
        start = time.perf_counter()
        for a in dm_actions:
            if dm.step(a).last():
                dm.reset()
        t_dm[k] = time.perf_counter() - start

    def ratio(sel) -> float:
        return (calls * env.num_envs / t_vec[sel].sum()) / (dm_steps / t_dm[sel].sum())

    parts = np.array_split(np.arange(slices), groups)
    return ratio(slice(None)), [ratio(p) for p in parts]


class _Ceilings:
    """The physics alone, from the vector env's start states (reset(seed=0)), zero control."""

    def __init__(self, env, nthread: int, nstep: int):
        self.nthread, self.nstep, B = nthread, nstep, env.num_envs
        self.stage = env.layout.step_stage  # the stages the env computes at each new state
        env.reset(seed=0)
        self.rows = env.buffers.state.copy()  # mjSTATE_INTEGRATION
        # stock MuJoCo: mujoco.rollout of the task's model (full-physics states)
        self.model = suite.load("brachiation", "swing_grasp").physics.model.ptr
        scratch = mujoco.MjData(self.model)
        full = mujoco.mjtState.mjSTATE_FULLPHYSICS
        self.initial = np.empty((B, mujoco.mj_stateSize(self.model, full)))
        for i in range(B):
            mujoco.mj_setState(self.model, scratch, self.rows[i], mujoco.mjtState.mjSTATE_INTEGRATION)
            mujoco.mj_getState(self.model, scratch, self.initial[i], full)
        self.datas = [mujoco.MjData(self.model) for _ in range(nthread)]
        self.control = np.zeros((B, nstep, self.model.nu))
        self.state = np.empty((B, nstep, self.initial.shape[1]))
        self.sensordata = np.empty((B, nstep, self.model.nsensordata))
        self.pool = rollout.Rollout(nthread=nthread)
        # the env's own physics: a Batch of its model, bound as the env binds it
        self.batch = self._batch(batch_model(), B, nthread)
        # its variants, to show what each saving is worth: the contact stages on, and
        # (a different model, for comparison only) the implicitfast integrator
        self.with_contacts = self._batch(batch_model(), B, nthread, free=False)
        implicit = batch_model()
        implicit.opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        self.implicitfast = self._batch(implicit, B, nthread, persistent=True)

    @staticmethod
    def _batch(model, B: int, nthread: int, free: bool = True, persistent: bool = False):
        batch = mujoco.batch.Batch(model, B, nthread, persistent)
        for name in (
            "qpos",
            "qvel",
            "time",
            "site_xpos",
            "xpos",
            "sensordata",
            "ncon",
            "geom_xpos",
            "geom_xmat",
            "cdof",
            "subtree_com",
        ):
            batch.bind(name)
        if free:
            batch.expand("opt.disableflags")[:] |= int(ContactFreeSteps.FLAGS)
        return batch

    def rollout_rate(self) -> float:
        start = time.perf_counter()
        self.pool.rollout(
            self.model,
            self.datas,
            self.initial,
            self.control,
            nstep=self.nstep,
            state=self.state,
            sensordata=self.sensordata,
        )
        return self.state.shape[0] * self.nstep / (time.perf_counter() - start)

    def batch_rate(self, batch=None, profiler_off: bool = True) -> float:
        batch = self.batch if batch is None else batch
        batch.state[:] = self.rows
        batch.bind("ctrl")[:] = 0.0
        batch.forward(stage=_STAGE_VEL)
        start = time.perf_counter()
        if profiler_off:
            with PROFILER_OFF:
                for _ in range(self.nstep):
                    batch.step(stage=self.stage)
        else:
            for _ in range(self.nstep):
                batch.step(stage=self.stage)
        return self.rows.shape[0] * self.nstep / (time.perf_counter() - start)

    def close(self) -> None:
        self.pool.close()


def run(quick: bool) -> list[dict]:
    n_steps, n_calls, repeats = (1000, 20, 2) if quick else (3000, 200, 4)
    threads = sorted({1, os.cpu_count() or 1})
    envs = {n: batched.make("swing_grasp", num_envs=NUM_ENVS, seed=0, nthread=n) for n in threads}
    ceilings = {n: _Ceilings(envs[n], n, n_calls) for n in threads}
    # warm up both, then measure each in turn, interleaved to share any drift in load
    for env in envs.values():
        _vector_rate(env, 5, 1)
    _dm_control_rate(200, 1)
    rates = {n: 0.0 for n in threads}
    cpu_rates = {n: 0.0 for n in threads}
    stock = {n: 0.0 for n in threads}
    own = {n: 0.0 for n in threads}
    variants = {"profiler on": 0.0, "contact stages on": 0.0, "implicitfast": 0.0}
    baseline = 0.0
    for _ in range(repeats):
        for n, env in envs.items():
            wall, cpu = _vector_rate(env, n_calls, 1)
            rates[n], cpu_rates[n] = max(rates[n], wall), max(cpu_rates[n], cpu)
        baseline = max(baseline, _dm_control_rate(n_steps, 1))
        for n in envs:
            stock[n] = max(stock[n], ceilings[n].rollout_rate())
            own[n] = max(own[n], ceilings[n].batch_rate())
        one = ceilings[1]
        for key, rate in (
            ("profiler on", one.batch_rate(profiler_off=False)),
            ("contact stages on", one.batch_rate(one.with_contacts)),
            ("implicitfast", one.batch_rate(one.implicitfast)),
        ):
            variants[key] = max(variants[key], rate)
    baseline_quiet = _dm_control_rate(n_steps, 3, profiler=False)
    best = max(rates, key=rates.get)
    value = rates[best]
    load = os.getloadavg()[0]
    ratio, spread = _interleaved_ratio(envs[best], 6 if quick else 30, 20 if quick else 100, 600 if quick else 3000)
    listed = ", ".join(f"{r:.2f}" for r in spread)
    # the same speed-up with the bookkeeping in numpy (the path of a checkout without the built kernel)
    numpy_env = batched.make("swing_grasp", num_envs=NUM_ENVS, seed=0, nthread=best, use_kernel=False)
    _vector_rate(numpy_env, 5, 1)
    ratio_np, spread_np = _interleaved_ratio(
        numpy_env, 6 if quick else 30, 20 if quick else 100, 600 if quick else 3000
    )
    numpy_env.close()
    listed_np = ", ".join(f"{r:.2f}" for r in spread_np)
    per_thread = ", ".join(f"{n} thread{'s' * (n > 1)}: {r:.0f}/s" for n, r in rates.items())
    backend = envs[best].backend
    name = (
        f"batched.make swing_grasp B={NUM_ENVS} ({per_thread}; {os.cpu_count()} CPUs, "
        f"load {load:.1f}; bookkeeping in {backend})"
    )
    base_name = "suite swing_grasp env.step (dm_control, one process)"
    for env in envs.values():
        env.close()
    for c in ceilings.values():
        c.close()
    rows = [
        {
            "name": name + " rate",
            "value": value,
            "unit": "env steps/s",
            "baseline_name": base_name + " (best repeat)",
            "baseline_value": baseline,
            "ratio": value / baseline,
            "goal": f">= {GOAL_RATE:.0f} env steps/s",
            "met": bool(value >= GOAL_RATE),
            "load_1min": load,
            "threads": best,
        },
        {
            "name": name + f" speed-up (interleaved 0.2 s slices, {best} threads; groups of five: {listed})",
            "value": ratio,
            "unit": "x",
            "baseline_name": base_name + ", in the slices between",
            "baseline_value": baseline,
            "ratio": ratio,
            "goal": f">= {GOAL_RATIO:g}x baseline",
            "met": bool(ratio >= GOAL_RATIO),
            "load_1min": load,
            "threads": best,
        },
        {
            "name": f"batched.make swing_grasp B={NUM_ENVS}, bookkeeping in numpy (use_kernel=False), speed-up "
            f"(interleaved 0.2 s slices, {best} threads; groups of five: {listed_np})",
            "value": ratio_np,
            "unit": "x",
            "baseline_name": base_name + ", in the slices between",
            "baseline_value": baseline,
            "ratio": ratio_np,
            "goal": "info",
            "met": True,
            "load_1min": load,
            "threads": best,
        },
    ]
    for n in threads:
        t = f"{n} thread{'s' * (n > 1)}"
        env_name = f"vector env, {t} (ratio: its fraction of this ceiling)"
        rows += [
            {
                "name": f"batched.make swing_grasp B={NUM_ENVS}, {t}, per CPU-second of the process",
                "value": cpu_rates[n],
                "unit": "env steps/CPU-s",
                "baseline_name": "wall-clock rate",
                "baseline_value": rates[n],
                "ratio": cpu_rates[n] / rates[n],
                "goal": "info",
                "met": True,
                "load_1min": load,
                "threads": n,
            },
            {
                "name": f"physics ceiling, mujoco.rollout of the task model, B={NUM_ENVS}, zero control, {t}",
                "value": stock[n],
                "unit": "env steps/s",
                "baseline_name": env_name,
                "baseline_value": rates[n],
                "ratio": rates[n] / stock[n],
                "goal": "info",
                "met": True,
                "load_1min": load,
                "threads": n,
            },
            {
                "name": f"physics ceiling, the vector env's Batch alone (contact stages and profiler off), {t}",
                "value": own[n],
                "unit": "env steps/s",
                "baseline_name": env_name,
                "baseline_value": rates[n],
                "ratio": rates[n] / own[n],
                "goal": "info",
                "met": True,
                "load_1min": load,
                "threads": n,
            },
        ]
    own_name = "the vector env's Batch alone, 1 thread (ratio: this variant's speed against it)"
    for key, label in (
        ("profiler on", "with MuJoCo's profiler on (the bindings' default)"),
        ("contact stages on", "with the contact and constraint stages on"),
        ("implicitfast", "with the implicitfast integrator (a different model)"),
    ):
        rows.append(
            {
                "name": f"physics, the vector env's Batch alone, 1 thread, {label}",
                "value": variants[key],
                "unit": "env steps/s",
                "baseline_name": own_name,
                "baseline_value": own[1],
                "ratio": variants[key] / own[1],
                "goal": "info",
                "met": True,
                "load_1min": load,
                "threads": 1,
            }
        )
    rows.append(
        {
            "name": "suite swing_grasp env.step with the profiler off (batched.profiler.PROFILER_OFF)",
            "value": baseline_quiet,
            "unit": "steps/s",
            "baseline_name": base_name,
            "baseline_value": baseline,
            "ratio": baseline_quiet / baseline,
            "goal": "info",
            "met": True,
            "load_1min": load,
            "threads": 1,
        }
    )
    return rows


if __name__ == "__main__":
    import json
    import sys

    print(json.dumps(run("--quick" in sys.argv), indent=2))
