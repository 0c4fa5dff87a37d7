"""Success of the swing under the robustness study's scenarios: the share of 1,000 seeded
``swing_grasp`` episodes (seeds 1000-1999) that grasp with TVLQR tracking the least-effort swing,
against PD on the same episodes, under the ``realistic`` scenario and with each of its factors
alone at twice its level (``brachiation-mj robustness --episodes 1000 --seed 1000``, with
``--scenario nominal --mass 0.2`` and so on for a factor alone).

Goals, the study's: TVLQR grasps in at least 99 % of the realistic episodes and 95 % with each
factor alone at 2x. The episodes run serially in this process (``workers=0``); ``--quick`` runs
100 of each.
"""

from __future__ import annotations

SEED = 1000
EPISODES = 1000
CONTROLLER = "tvlqr"
BASELINE = "pd"
#: Each factor alone at this multiple of its realistic level.
FACTOR_SCALE = 2.0
REALISTIC_GOAL = 0.99
FACTOR_GOAL = 0.95
#: The CLI's options that set each factor alone at 2x (the realistic levels times two).
FACTOR_OPTIONS = {
    "mass": "--mass 0.2",
    "motor": "--motor 0.2",
    "friction": "--friction 0.04",
    "start": "--start-angle 2 --start-velocity 6",
    "encoder": "--encoder 1000",
    "delay": "--delay 0.01",
}


def _failures(result) -> str:
    return ", ".join(f"{n} {status}" for status, n in result.failures().items()) or "none"


def run(quick: bool = False) -> list[dict]:
    from brachiation_mj.planning import plan_cache
    from brachiation_mj.sim import scenario as sc
    from brachiation_mj.studies import robustness

    episodes = 100 if quick else EPISODES
    trajectory = plan_cache.plan("auto").trajectory
    cases = [("realistic", sc.REALISTIC, "", REALISTIC_GOAL)] + [
        (f"{f} alone at {FACTOR_SCALE:g}x", sc.REALISTIC.only(f).scaled(FACTOR_SCALE), FACTOR_OPTIONS[f], FACTOR_GOAL)
        for f in sc.FACTORS
    ]
    jobs = [(c, label, levels) for label, levels, _, _ in cases for c in (CONTROLLER, BASELINE)]
    results, _ = robustness.evaluate_many(trajectory, jobs, episodes, seed=SEED, workers=0)
    rows = []
    for k, (label, _, options, goal) in enumerate(cases):
        mine, base = results[2 * k], results[2 * k + 1]
        command = f"brachiation-mj robustness --episodes {episodes} --seed {SEED} --controller both" + (
            f" --scenario nominal {options}" if options else ""
        )
        rows.append(
            {
                "name": f"swing_grasp, {CONTROLLER}, {label}: share of {episodes} episodes (seeds {SEED}-"
                f"{SEED + episodes - 1}) grasped; failures: {_failures(mine)} ({BASELINE}: {_failures(base)}); "
                f"`{command}`",
                "value": mine.success_rate,
                "unit": "share",
                "baseline_name": f"{BASELINE}, the same episodes",
                "baseline_value": base.success_rate,
                "ratio": mine.success_rate / base.success_rate if base.success_rate > 0 else None,
                "goal": f">= {goal:g}",
                "met": mine.success_rate >= goal,
                "episodes": episodes,
                "failures": mine.failures(),
                "baseline_failures": base.failures(),
            }
        )
    return rows
