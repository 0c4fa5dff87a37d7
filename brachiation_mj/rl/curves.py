"""Learning curves: a run's curve.csv and curve.png, and several runs' curves in one figure."""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path

import numpy as np

from brachiation_mj.atomic import atomic_path

#: The columns of curve.csv, one row per logging interval: the interval's last step, the wall
#: time (s), the training episodes finished in it, their grasp rate, mean return and length
#: (steps), and the grasp test they ran with (the curriculum's, else the task's).
CURVE_FIELDS: tuple[str, ...] = (
    "steps",
    "wall_s",
    "episodes",
    "success_rate",
    "mean_return",
    "mean_length",
    "capture_radius_m",
    "max_grasp_speed_mps",
)


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def write_curve(rows: list[dict], out: Path, title: str) -> None:
    """curve.csv and curve.png in ``out``, each written to a temporary name and renamed."""
    with atomic_path(out / "curve.csv") as tmp, open(tmp, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=CURVE_FIELDS)
        writer.writeheader()
        writer.writerows(rows)
    plt = _pyplot()
    steps = np.array([r["steps"] for r in rows], dtype=float)
    fig, ax = plt.subplots(figsize=(7, 4), constrained_layout=True)
    ax.plot(steps, [100 * r["success_rate"] for r in rows], color="C0")
    ax.set_xlabel("environment steps (control steps)")
    ax.set_ylabel("grasps in the interval's episodes (%)", color="C0")
    ax.set_ylim(-2, 102)
    ax2 = ax.twinx()
    ax2.plot(steps, [r["mean_return"] for r in rows], color="C1")
    ax2.set_ylabel("mean episode return", color="C1")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    with atomic_path(out / "curve.png") as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)


def run_label(config: dict, evaluation: dict) -> str:
    """A run's legend entry from its config.json and evaluation.json."""
    scratch = config.get("residual") in (None, "none (from scratch)")
    hp = config["hyperparameters"]
    parts = ["from scratch" if scratch else "residual"]
    if hp.get("reward", "task") == "potential":
        parts.append("potential")
    if hp.get("use_sde"):
        parts.append("gSDE")
    if hp.get("curriculum", "none") != "none":
        parts.append("curriculum")
    randomize = config.get("task_kwargs", {}).get("randomize")
    task = config["task"] + (f" ({randomize})" if randomize else "")
    return (
        f"{task}, {' + '.join(parts)}, seed {config['seed']}: "
        f"{config['wall_s'] / 60:.0f} min, eval {100 * evaluation['success_rate']:.0f} % "
        f"of {evaluation['episodes']}, load {config['load_average_before'].split()[0]}"
    )


def plot_runs(runs: list[Path], out_png: Path) -> None:
    """The grasp rate of several runs' curve.csv against steps, in one PNG (atomic); each
    run labelled by its config.json (task, residual or not, options, seed, wall time). Rows
    trained with a looser grasp test than the task's (the curriculum) are drawn dotted."""
    plt = _pyplot()
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 4.6 + 0.18 * len(runs)), layout="constrained")
    for k, run in enumerate(runs):
        with open(run / "curve.csv", newline="") as f:
            rows = list(csv.DictReader(f))
        config = json.loads((run / "config.json").read_text())
        ev = json.loads((run / "evaluation.json").read_text())
        label = run_label(config, ev)
        steps = np.array([int(r["steps"]) for r in rows])
        rate = np.array([100 * float(r["success_rate"]) for r in rows])
        ret = np.array([float(r["mean_return"]) for r in rows])
        radius = np.array([float(r.get("capture_radius_m") or "nan") for r in rows])
        loose = radius > min(radius.min(), 0.005) + 1e-12  # NaN (no radius column): not loose
        color = f"C{k}"
        ax.plot(steps, rate, color=color, label=label, lw=1.4)
        ax2.plot(steps, ret, color=color, lw=1.4)
        if loose.any():
            last = int(np.flatnonzero(loose)[-1]) + 1
            ax.plot(steps[: last + 1], rate[: last + 1], color="white", lw=1.6, ls=(0, (1, 2)))
    ax.set_xlabel("environment steps (10 ms control steps)")
    ax.set_ylabel("grasps among the training episodes of the interval (%)")
    ax.set_ylim(-2, 102)
    ax.axhline(90, color="gray", lw=0.8, ls="--")
    ax2.set_xlabel("environment steps (10 ms control steps)")
    ax2.set_ylabel("mean episode return (the task's reward)")
    fig.legend(*ax.get_legend_handles_labels(), fontsize=8, loc="outside lower center")
    for a in (ax, ax2):
        a.grid(alpha=0.3)
    fig.suptitle(
        f"PPO (stable-baselines3), {os.cpu_count()} CPUs shared (1-min load average at "
        "the start of each run); dotted: grasp test looser than the task's (curriculum)",
        fontsize=9,
    )
    with atomic_path(out_png) as tmp:
        fig.savefig(tmp, format="png", dpi=100)
    plt.close(fig)
