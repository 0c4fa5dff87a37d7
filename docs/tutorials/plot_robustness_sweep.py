# ruff: noqa: E402  (a tutorial imports each part where it is introduced)
"""
A robustness sweep
==================

How far can the robot's hook friction grow before the controllers stop catching the bar? A
Monte Carlo over one factor of the model error, for the feed-forward + PD tracker and the
time-varying LQR, on the least-effort swing, with its plot.

The budget here is a few episodes per level (``BRACHIATION_MJ_DOCS_BUDGET``); the robustness
guide gives the command for the study at 100 or 1,000 episodes.
"""

# %%
# The swing and the scenario
# --------------------------
# A :class:`~brachiation_mj.sim.scenario.Scenario` says what the controller does not know. The
# nominal scenario changes nothing; the sweep then sets one factor, the hook friction mu1 drawn
# uniformly in [0, L] N m s per episode.
import os
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt

from brachiation_mj.planning import collocation
from brachiation_mj.sim import scenario
from brachiation_mj.studies import robustness
from brachiation_mj.studies.robustness_conditions import SWEEP_FACTORS

FULL = os.environ.get("BRACHIATION_MJ_DOCS_BUDGET", "full") == "full"
EPISODES = 20 if FULL else 2
LEVELS = (0.0, 0.04, 0.08) if FULL else (0.0, 0.08)

swing = collocation.solve(0.646).trajectory
print(SWEEP_FACTORS["friction"])

# %%
# The sweep
# ---------
# Episode k of each level has the seed 1000 + k, so both controllers meet the same draws.
# ``workers=0`` runs the episodes in this process; without it they go to a Dask cluster of one
# worker per core.
table, results, info = robustness.sweep(
    swing, scenario.NOMINAL, "friction", LEVELS, episodes=EPISODES, seed=1000, workers=0
)
for controller, rates in table["success_rate"].items():
    print(controller, ", ".join(f"L={level:g}: {100 * rate:.0f} %" for level, rate in zip(LEVELS, rates)))

# %%
# The plot
# --------
# :func:`brachiation_mj.render.robustness_figures.plot_sweep` writes the success rate against the
# level, one line per controller (``brachiation-mj robustness --sweep ... --plot FILE`` draws
# the same).
from brachiation_mj.render.robustness_figures import plot_sweep

path = plot_sweep(table, Path(tempfile.mkdtemp()) / "friction.png")
fig, ax = plt.subplots(figsize=(6, 4))
ax.imshow(plt.imread(path))
ax.set_axis_off()
fig.tight_layout()
