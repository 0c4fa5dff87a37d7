"""Success of the 22-bar regular ladder traversal (20 swings) by the gait with TVLQR, against the
same episodes with PD: the share of episodes that reach the last bar, with the start noise only
(the nominal robot, its true state: ``brachiation-mj ladder --episodes 100``) and under the
``realistic`` scenario (``--scenario realistic``), 100 seeded episodes each (seeds 0-99), failures
by status.

The episodes run serially in this process (``workers=0``), the plans read from the plan cache (or
planned) first. ``--quick`` runs 20 episodes of each. No goal is set: the figures are reported.
"""

from __future__ import annotations

BARS = 22
EPISODES = 100
SEED = 0
CONTROLLERS = ("tvlqr", "pd")
SCENARIOS = ("start noise only", "realistic")


def _failures(evaluation) -> str:
    failures = evaluation.failures()
    return ", ".join(f"{n} {status}" for status, n in sorted(failures.items())) or "none"


def run(quick: bool = False) -> list[dict]:
    from brachiation_mj.sim import scenario as sc
    from brachiation_mj.studies import traversals

    episodes = 20 if quick else EPISODES
    rows = []
    for label in SCENARIOS:
        options = {} if label == "start noise only" else {"scenario": sc.REALISTIC}
        got = {
            c: traversals.evaluate(episodes, SEED, workers=0, bars=BARS, controller=c, **options)[0]
            for c in CONTROLLERS
        }
        tvlqr, pd = got["tvlqr"], got["pd"]
        command = f"brachiation-mj ladder --episodes {episodes} --seed {SEED} --controller tvlqr" + (
            " --scenario realistic" if options else ""
        )
        rows.append(
            {
                "name": f"{BARS}-bar ladder ({BARS - 2} swings), tvlqr, {label}: share of {episodes} episodes "
                f"(seeds {SEED}-{SEED + episodes - 1}) reaching the last bar; failures: {_failures(tvlqr)} "
                f"(pd: {_failures(pd)}); `{command}`",
                "value": tvlqr.success_rate,
                "unit": "share",
                "baseline_name": "pd, the same episodes",
                "baseline_value": pd.success_rate,
                "ratio": tvlqr.success_rate / pd.success_rate if pd.success_rate > 0 else None,
                "goal": "reported",
                "met": True,
                "episodes": episodes,
                "failures": tvlqr.failures(),
                "pd_failures": pd.failures(),
                "failed_seeds": [r.seed for r in tvlqr.results if not r.reached_end],
            }
        )
    return rows
