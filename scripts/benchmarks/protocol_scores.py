"""The RealAIGym robustness protocol's scores for TVLQR and for TVLQR behind the delay predictor,
each against PD on the same episodes: each of the six criteria (21 levels, seed 1000; first-attempt
grasps, scored as the benchmark scores them) and the overall score, the mean of the six, for the
least-effort swing (``brachiation-mj robustness --protocol realaigym --controller
tvlqr,tvlqr-predictor,pd --seed 1000``).

The episodes run serially in this process (``workers=0``); each row gives its episode count per
controller. ``--quick`` plays 3 levels per criterion. No goal is set: the scores are reported.
"""

from __future__ import annotations

SEED = 1000
CONTROLLERS = ("tvlqr", "tvlqr-predictor")
BASELINE = "pd"


def run(quick: bool = False) -> list[dict]:
    from brachiation_mj.planning import plan_cache
    from brachiation_mj.studies.realaigym import criteria, protocol

    levels = 3 if quick else criteria.LEVELS
    trajectory = plan_cache.plan("auto").trajectory
    config = protocol.Config(controllers=(*CONTROLLERS, BASELINE), seed=SEED, levels=levels, workers=0)
    result = protocol.run(trajectory, config)
    command = (
        f"brachiation-mj robustness --protocol realaigym --controller {','.join(config.controllers)} --seed {SEED}"
        + (f" --levels {levels}" if quick else "")
    )
    return [row for c in CONTROLLERS for row in controller_rows(result, c, command)]


def controller_rows(result, controller: str, command: str) -> list[dict]:
    """One row per criterion and the overall score of ``controller``, against :data:`BASELINE`."""
    from brachiation_mj.studies.realaigym import criteria, protocol

    levels = result.config.levels
    mine, base = result.scores(controller), result.scores(BASELINE)
    rows = []
    for name in criteria.CRITERIA:
        episodes = protocol.episodes_per_controller((name,), levels)
        failed = len(result.failures(controller, name))
        rows.append(
            {
                "name": f"RealAIGym criterion {name}, {controller}, seed {SEED}, {levels} levels, {episodes} "
                f"episodes per controller ({failed} not grasped at the first attempt): score",
                "value": mine[name],
                "unit": "score",
                "baseline_name": f"{BASELINE}, the same episodes",
                "baseline_value": base[name],
                "ratio": mine[name] / base[name] if base[name] > 0 else None,
                "goal": "reported",
                "met": True,
                "episodes": episodes,
                "not_grasped": failed,
                "baseline_not_grasped": len(result.failures(BASELINE, name)),
            }
        )
    total = protocol.episodes_per_controller(None, levels)
    overall, overall_base = result.overall(controller), result.overall(BASELINE)
    rows.append(
        {
            "name": f"RealAIGym overall score (the mean of the six), {controller}, seed {SEED}, {total} episodes "
            f"per controller; `{command}`",
            "value": overall,
            "unit": "score",
            "baseline_name": f"{BASELINE}, the same episodes",
            "baseline_value": overall_base,
            "ratio": overall / overall_base if overall_base > 0 else None,
            "goal": "reported",
            "met": True,
            "episodes": total,
            "scores": mine,
            "baseline_scores": base,
        }
    )
    return rows
