"""The RealAIGym protocol's bar chart: one group per criterion, one bar per controller.

As the benchmark's leaderboard shows its robustness scores; the legend gives each
controller's overall score (the mean of the six). PNG (or the format of the file's suffix),
written atomically.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from brachiation_mj.errors import ParameterError
from brachiation_mj.render.figure_files import pyplot, save_figure


def plot_scores(scores: Mapping[str, Mapping[str, float]], path: str | Path, title: str = "") -> Path:
    """``scores[controller][criterion]`` (each in [0, 1]) as grouped bars in ``path``."""
    if not scores:
        raise ParameterError("no scores to plot")
    controllers = list(scores)
    criteria = list(next(iter(scores.values())))
    if not criteria or any(list(s) != criteria for s in scores.values()):
        raise ParameterError("every controller needs the same criteria")
    plt = pyplot()
    x = np.arange(len(criteria))
    width = 0.8 / len(controllers)
    fig, ax = plt.subplots(figsize=(1.4 * len(criteria) + 2.0, 3.8))
    for i, c in enumerate(controllers):
        vals = [scores[c][k] for k in criteria]
        ax.bar(x + (i - (len(controllers) - 1) / 2) * width, vals, width, label=f"{c} (overall {np.mean(vals):.3f})")
    ax.set_xticks(x, criteria)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("score")
    if title:
        ax.set_title(title)
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    return save_figure(fig, path)


__all__ = ["plot_scores"]
