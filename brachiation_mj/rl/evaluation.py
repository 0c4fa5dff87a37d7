"""Evaluation episodes of a trained policy, or of the planned swing tracked by a controller.

Episode k of an evaluation with seed S starts from ``RandomState(S + k)``, k = 0..episodes-1;
the default S = :data:`EVAL_SEED_BASE` = 10**6 is never a training seed (training env i of
seed s starts from RandomState(1000 s + i), s <= 998). The policy acts deterministically (its
mean action), and the task keeps its own grasp test (capture radius, grasp speed).
"""

from __future__ import annotations

from collections import Counter
from typing import Any

import numpy as np

from brachiation_mj.rl.config import EVAL_SEED_BASE
from brachiation_mj.rl.envs import STATUSES, hand_distance, hand_speed, make_env
from brachiation_mj.rl.residual import FeedForward, applied_actions


def failures(statuses: list[str]) -> dict[str, int]:
    """How many episodes ended in each status other than ``grasped``."""
    return dict(Counter(s for s in statuses if s != "grasped"))


def seeds_text(seed: int, episodes: int) -> str:
    """The evaluation's seeds as its JSON states them."""
    return f"RandomState({seed} + k), k = 0..{episodes - 1}"


def evaluate(
    model,
    task: str,
    episodes: int,
    normalizer=None,
    feed_forward: FeedForward | None = None,
    *,
    seed: int = EVAL_SEED_BASE,
    **task_kwargs: Any,
) -> dict:
    """``episodes`` episodes of ``task`` (``task_kwargs``) run by ``model`` (SB3's ``predict``,
    deterministic) through ``normalizer`` (a VecNormalize's observation statistics, or None)
    and ``feed_forward`` (the actions are residuals to it, or None); episode k from
    RandomState(seed + k). Per episode the status, return, and hook2_tip's closest approach to
    bar_target (distance, and speed there) -- what a failed grasp missed by."""
    env = make_env(task, episodes, seed, **task_kwargs)
    grasp_test = {
        "capture_radius_m": float(env.capture_radius_m),
        "max_grasp_speed_mps": float(env.max_grasp_speed_mps),
    }
    obs, _ = env.reset()
    done = np.zeros(episodes, dtype=bool)
    status = np.zeros(episodes, dtype=np.int64)
    ret = np.zeros(episodes)
    closest = np.full(episodes, np.inf)
    speed_there = np.full(episodes, np.nan)
    steps = np.zeros(episodes, dtype=np.int64)
    while not done.all():
        x = normalizer.normalize_obs(obs) if normalizer is not None else obs
        action, _ = model.predict(x, deterministic=True)
        obs, reward, terminated, truncated, info = env.step(applied_actions(action, obs, feed_forward))
        live = ~done
        ret[live] += reward[live]
        steps[live] += 1
        distance = hand_distance(obs)
        speed = hand_speed(obs)
        closer = live & (distance < closest)
        closest[closer] = distance[closer]
        speed_there[closer] = speed[closer]
        ended = live & (terminated | truncated)
        status[ended] = info["status"][ended]
        done |= ended
    env.close()
    names = [STATUSES[int(s)] for s in status]
    return {
        "task": task,
        "task_kwargs": task_kwargs,
        "episodes": episodes,
        "seed": seed,
        "seeds": seeds_text(seed, episodes),
        "grasp_test": grasp_test,
        "success_rate": names.count("grasped") / episodes,
        "failures": failures(names),
        "mean_return": float(ret.mean()),
        "closest_distance_m": {"median": float(np.median(closest)), "min": float(closest.min())},
        "speed_at_closest_mps": {"median": float(np.median(speed_there))},
        "episodes_detail": [
            {
                "seed": seed + k,
                "status": names[k],
                "return": float(ret[k]),
                "steps": int(steps[k]),
                "closest_distance_m": float(closest[k]),
                "speed_at_closest_mps": float(speed_there[k]),
            }
            for k in range(episodes)
        ],
    }


def evaluate_reference(
    trajectory, task: str, episodes: int, controller: str = "tvlqr", *, seed: int = EVAL_SEED_BASE, **task_kwargs: Any
) -> dict:
    """The planned swing tracked by ``controller`` (tvlqr or pd) on the evaluation episodes
    (RandomState(seed + k)): the controller reads the *observation* (angles from
    ``orientations``, ``velocity``, the time from ``time_remaining``), what the policy sees --
    with ``randomize`` the encoders' readings -- once per control step of ``task``."""
    from brachiation_mj import suite
    from brachiation_mj.control.choice import make as make_controller

    ctrl = make_controller(controller, trajectory, motor=trajectory.motor)
    supply = float(trajectory.motor.rated_voltage)
    names, times, speeds = [], [], []
    for k in range(episodes):
        env = suite.load("brachiation", task, task_kwargs={"random": seed + k, **task_kwargs})
        ts = env.reset()
        ctrl.reset()
        while not ts.last():
            o = ts.observation
            q = np.arctan2(o["orientations"][:3], o["orientations"][3:])
            t = env.task.time_limit - float(o["time_remaining"][0])
            ts = env.step(np.clip(np.asarray(ctrl.voltage(t, q, o["velocity"])) / supply, -1, 1))
        out = env.task.outcome
        names.append(out.status)
        if out.grasped:
            times.append(out.time_s)
            speeds.append(out.impact_speed_mps)
    return {
        "task": task,
        "task_kwargs": task_kwargs,
        "controller": controller,
        "episodes": episodes,
        "seed": seed,
        "seeds": seeds_text(seed, episodes),
        "success_rate": names.count("grasped") / episodes,
        "failures": failures(names),
        "grasp_time_s": times,
        "impact_speed_mps": speeds,
        "statuses": names,
    }


__all__ = ["EVAL_SEED_BASE", "evaluate", "evaluate_reference", "failures", "seeds_text"]
