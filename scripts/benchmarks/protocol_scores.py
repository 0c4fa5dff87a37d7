"""The RealAIGym robustness protocol's scores for TVLQR and for TVLQR behind the delay predictor,
each against PD on the same episodes: each of the six criteria (21 levels, seed 1000; first-attempt
grasps, scored as the benchmark scores them) and the overall score, the mean of the six, for the
least-effort swing (``brachiation-mj robustness --protocol realaigym --controller
tvlqr,tvlqr-predictor,pd --seed 1000``).

A row per retrying controller (:data:`RETRY_CONTROLLERS`) and held-out seed
(:data:`RETRY_SEEDS`; the pumping gain and the recovery's moves are set on seed 1000) is the
pulse criterion with retries (:data:`RETRY_ATTEMPTS` attempts in the 5 s episode): the share of
profiles that grasp in any attempt, the first-attempt share beside it, against the goal of 90 %.

The episodes run serially in this process (``workers=0``); each row gives its episode count per
controller. ``--quick`` plays 3 levels per criterion and the retries on one seed. No goal is set
for the scores: they are reported.
"""

from __future__ import annotations

SEED = 1000
CONTROLLERS = ("tvlqr", "tvlqr-predictor")
BASELINE = "pd"
RETRY_CONTROLLERS = ("tvlqr-retry", "tvlqr-pump", "tvlqr-recover")
RETRY_ATTEMPTS = 5
RETRY_SEEDS = (2000, 3000)
RETRY_GOAL = 0.90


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
    rows = [row for c in CONTROLLERS for row in controller_rows(result, c, command)]
    return rows + retry_rows(trajectory, RETRY_SEEDS[:1] if quick else RETRY_SEEDS)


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


def retry_rows(trajectory, seeds) -> list[dict]:
    """The pulse criterion with retries, one row per retrying controller and seed of ``seeds``."""
    from brachiation_mj.studies.realaigym import criteria, protocol

    rows = []
    for seed in seeds:
        cfg = protocol.Config(
            controllers=RETRY_CONTROLLERS, criteria=("pulses",), seed=seed, max_attempts=RETRY_ATTEMPTS, workers=0
        )
        result = protocol.run(trajectory, cfg)
        for c in RETRY_CONTROLLERS:
            share = result.with_retry(c, "pulses")
            first = result.first_attempt(c, "pulses")
            statuses: dict[str, int] = {}
            for r in result.records:
                if r.controller == c and not r.grasped:
                    statuses[r.status] = statuses.get(r.status, 0) + 1
            rows.append(
                {
                    "name": f"RealAIGym pulses with retries, {c}, seed {seed}, up to {RETRY_ATTEMPTS} attempts in "
                    f"{cfg.time_limit:g} s: share of the {criteria.PULSE_PROFILES} profiles grasped; not grasped: "
                    + (", ".join(f"{n} {k}" for k, n in sorted(statuses.items())) or "none")
                    + f"; `brachiation-mj robustness --protocol realaigym --controller {c} --criterion pulses "
                    f"--max-attempts {RETRY_ATTEMPTS} --seed {seed}`",
                    "value": share,
                    "unit": "share",
                    "baseline_name": "grasped on the first attempt",
                    "baseline_value": first,
                    "ratio": share / first if first > 0 else None,
                    "goal": f">= {RETRY_GOAL:g} with retries",
                    "met": share >= RETRY_GOAL,
                    "episodes": len([r for r in result.records if r.controller == c]),
                    "failures": statuses,
                }
            )
    return rows
