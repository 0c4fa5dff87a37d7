"""Many seeded ladder traversals (:func:`brachiation_mj.sim.gait.run_gait`) spread over workers.

Episode k of a run with seed S is ``run_gait(seed=S + k, config=config)`` (the ladder, the start
noise and, with a ``scenario``, the model factors all drawn from S + k: the same episode
wherever it runs). The episodes are cut into chunks (:func:`brachiation_mj.studies.robustness.chunk_size`)
and run on :mod:`brachiation_mj.studies.engine` (a LocalCluster of one single-threaded worker
process per core by default, ``workers=W``, or an existing cluster by ``scheduler``);
``workers=0`` runs them here, one after the other. The regular gap's two plans are made (or
read from the on-disk plan cache) here first and sent with every chunk, so no worker plans
them; an irregular ladder's other gaps are planned by the worker that meets them, through the
same on-disk cache (a second run plans nothing).

CLI: ``brachiation-mj ladder --episodes K`` (:mod:`brachiation_mj.cli.commands.ladder`).
"""

from __future__ import annotations

import time
from typing import Any

from brachiation_mj.checks import Progress, check_int, check_seed
from brachiation_mj.errors import ParameterError
from brachiation_mj.sim import swing_plans
from brachiation_mj.sim.gait import GaitConfig, make_config, run_gait
from brachiation_mj.sim.gait_result import GaitEvaluation, GaitResult


def run_chunk(unit: tuple) -> list[GaitResult]:
    """A work unit: (seeds, GaitConfig, plans to adopt) -> the episodes' results, in order."""
    seeds, config, plans = unit
    swing_plans.adopt_plans(plans)
    return [run_gait(seed=s, config=config) for s in seeds]


def evaluate(
    episodes: int = 100,
    seed: int = 0,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: Progress | None = None,
    **options,
) -> tuple[GaitEvaluation, dict[str, Any]]:
    """``episodes`` traversals at seeds ``seed`` .. ``seed + episodes - 1`` (``options`` as
    :func:`~brachiation_mj.sim.gait.run_gait`'s: ``config`` and GaitConfig fields, no
    ``frame_callback``); returns them as a :class:`~brachiation_mj.sim.gait_result.GaitEvaluation`
    (in index order) and where they ran (engine info, chunk size, wall time).
    ``progress(done, total, "episodes")``."""
    from brachiation_mj.studies.robustness import chunk_size

    episodes = check_int("episodes", episodes, low=1)
    seed = check_seed("seed", seed)
    if "frame_callback" in options:
        raise ParameterError("frame_callback cannot be sent to worker processes; use sim.gait.run_gait")
    config: GaitConfig = make_config(options.pop("config", None), **options)
    start = time.perf_counter()
    for hand in (1, 2):  # the regular swings, once, here
        swing_plans.plan_swing(hand, robot=config.robot, motor=config.motor)
    plans = swing_plans.known_plans()
    got: dict[int, GaitResult] = {}

    def units(n_workers: int) -> tuple[list[tuple], int]:
        size = chunk_size(episodes, n_workers)
        return [
            (tuple(seed + k for k in range(a, min(episodes, a + size))), config, plans)
            for a in range(0, episodes, size)
        ], size

    def on_result(unit, results) -> None:
        for s, r in zip(unit[0], results):
            got[s - seed] = r

    from brachiation_mj.studies import engine

    info, size = engine.run_units(
        run_chunk,
        units,
        workers=workers,
        scheduler=scheduler,
        on_result=on_result,
        weight=lambda u: len(u[0]),
        progress=progress,
        what="episodes",
    )
    info |= {"chunk_size": size, "wall_time_s": time.perf_counter() - start}
    return GaitEvaluation(tuple(got[k] for k in range(episodes)), seed), info


__all__ = ["evaluate", "run_chunk"]
