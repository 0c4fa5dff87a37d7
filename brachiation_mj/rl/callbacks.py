"""The learning curve's logger: a Stable-Baselines3 callback over the finished training episodes."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from brachiation_mj.checks import Progress, report
from brachiation_mj.rl.curves import write_curve
from brachiation_mj.rl.sb3_env import SB3VecEnv


class CurveLogger(BaseCallback):
    """Every ``interval`` steps: the grasp rate and mean return of the episodes finished
    since the last row (:data:`~brachiation_mj.rl.curves.CURVE_FIELDS`); rewrites curve.csv
    and curve.png in ``out`` atomically; stops the training at ``deadline``
    (``time.perf_counter()`` s). Each row is reported to ``progress`` as
    ``(steps, total_steps, "grasp 12.5 %  return 3.21")``."""

    def __init__(
        self,
        venv: SB3VecEnv,
        out: Path,
        interval: int,
        deadline: float,
        title: str,
        progress: Progress | None = None,
        total_steps: int | None = None,
    ):
        super().__init__()
        self.venv, self.out, self.interval, self.deadline = venv, out, interval, deadline
        self.title = title
        self.progress, self.total_steps = progress, total_steps
        self.rows: list[dict] = []
        self._seen = 0
        self._next = interval
        self._t0 = time.perf_counter()

    def _on_step(self) -> bool:
        now = time.perf_counter()
        over = now >= self.deadline
        if self.num_timesteps >= self._next or over:
            self._next += self.interval
            self.log_row()
        return not over

    def log_row(self) -> None:
        """Add a row for the episodes finished since the last one (none: no row)."""
        new = self.venv.episodes[self._seen :]
        self._seen = len(self.venv.episodes)
        if not new:
            return
        row: dict[str, Any] = {
            "steps": self.num_timesteps,
            "wall_s": round(time.perf_counter() - self._t0, 3),
            "episodes": len(new),
            "success_rate": sum(s == "grasped" for _, _, s in new) / len(new),
            "mean_return": float(np.mean([r for r, _, _ in new])),
            "mean_length": float(np.mean([n for _, n, _ in new])),
            "capture_radius_m": self.venv.env.capture_radius_m,
            "max_grasp_speed_mps": self.venv.env.max_grasp_speed_mps,
        }
        self.rows.append(row)
        report(
            self.progress,
            row["steps"],
            self.total_steps,
            f"{row['wall_s']:.0f} s  grasp {row['success_rate']:.1%}  return {row['mean_return']:.2f}",
        )
        write_curve(self.rows, self.out, self.title)
