"""Pictures of the robustness study (:mod:`brachiation_mj.studies.robustness`).

A sweep's success rate against the level of its factor, one line per controller
(:func:`plot_sweep`), and the grasp time and impact speed histograms of each controller's
grasps (:func:`plot_results`). Files in the format of their suffix (PNG without one), written
atomically (:mod:`~brachiation_mj.render.figure_files`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from brachiation_mj.render.figure_files import pyplot, save_figure
from brachiation_mj.studies.robustness import Result

#: Sizes (width, height) in inches of the sweep plot and of the histograms.
SWEEP_SIZE_IN: tuple[float, float] = (6.0, 4.0)
HISTOGRAMS_SIZE_IN: tuple[float, float] = (9.0, 3.6)
#: Bins of each histogram.
HISTOGRAM_BINS: int = 30


def plot_sweep(table: dict[str, Any], path: str | Path) -> Path:
    """Success rate against level, one line per controller, of a sweep's ``table`` (as
    :func:`brachiation_mj.studies.robustness.sweep` returns it)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=SWEEP_SIZE_IN)
    for c, rates in table["success_rate"].items():
        ax.plot(table["levels"], [100.0 * r for r in rates], marker="o", label=c)
    ax.set_xlabel(f"{table['factor']} ({table['meaning']})")
    ax.set_ylabel(f"grasps (% of {table['episodes']} episodes, seeds {table['seed']}..)")
    ax.set_ylim(-2, 102)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    return save_figure(fig, path)


def plot_results(results: Sequence[Result], path: str | Path) -> Path:
    """Grasp time and impact speed histograms of each controller's grasps in ``results``."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=HISTOGRAMS_SIZE_IN)
    for r in results:
        label = f"{r.controller}: {r.successes}/{r.n}"
        axes[0].hist(r.grasp_times_s, bins=HISTOGRAM_BINS, alpha=0.6, label=label)
        axes[1].hist(r.impact_speeds_mps, bins=HISTOGRAM_BINS, alpha=0.6, label=label)
    axes[0].set_xlabel("grasp time (s)")
    axes[1].set_xlabel("impact speed (m/s)")
    for ax in axes:
        ax.set_ylabel("episodes")
        ax.legend()
    fig.tight_layout()
    return save_figure(fig, path)


__all__ = ["HISTOGRAMS_SIZE_IN", "HISTOGRAM_BINS", "SWEEP_SIZE_IN", "plot_results", "plot_sweep"]
