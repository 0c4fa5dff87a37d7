"""The identification report: measured against simulated traces and the residuals, in a folder.

:func:`write_report` writes, atomically (the folder appears whole or not at all):

- ``traces_<k>.png``: each log's measured channels against those simulated by the prior and by
  the identified plant;
- ``residuals_<k>.png``: measured minus simulated (identified), per channel;
- ``identification.json``: every parameter (value, 95 % interval, prior, determined), the
  identifiability analysis and the fit's RMS errors;
- ``params.toml``: the identified plant (:mod:`brachiation_mj.sysid.params_file`).
"""

from __future__ import annotations

import json
from pathlib import Path

from brachiation_mj.atomic import atomic_directory
from brachiation_mj.sysid.identification import Identification, Problem
from brachiation_mj.sysid.params_file import format_params

UNITS = {"theta1": "rad", "theta2": "rad", "theta3": "rad", "i2": "A", "i3": "A"}


def write_report(folder: str | Path, problem: Problem, result: Identification) -> Path:
    """Write the report of ``result`` on ``problem``'s logs to ``folder`` (replaced as a whole)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder = Path(folder)
    prior_pred = problem.predictions(problem.prior)
    fit_pred = problem.predictions(result.plant)
    with atomic_directory(folder) as tmp:
        for k, (seq, p0, p1) in enumerate(zip(problem.sequences, prior_pred, fit_pred)):
            n = len(seq.channels)
            fig, axes = plt.subplots(n, 1, figsize=(10, 2.2 * n), sharex=True, squeeze=False)
            for j, c in enumerate(seq.channels):
                ax = axes[j, 0]
                ax.plot(seq.times, seq.measured[:, j], "k-", lw=1.2, label="measured")
                ax.plot(seq.times, p0[:, j], "C1--", lw=0.9, label="prior")
                ax.plot(seq.times, p1[:, j], "C0-", lw=0.9, label="identified")
                ax.set_ylabel(f"{c} ({UNITS[c]})")
            axes[0, 0].legend(loc="upper right", ncol=3, fontsize=8)
            axes[-1, 0].set_xlabel("time (s)")
            fig.suptitle(f"log {k}: measured and simulated")
            fig.tight_layout()
            fig.savefig(tmp / f"traces_{k}.png", dpi=90)
            plt.close(fig)
            fig, axes = plt.subplots(n, 1, figsize=(10, 1.8 * n), sharex=True, squeeze=False)
            for j, c in enumerate(seq.channels):
                axes[j, 0].plot(seq.times, seq.measured[:, j] - p1[:, j], "C3-", lw=0.8)
                axes[j, 0].set_ylabel(f"{c} ({UNITS[c]})")
            axes[-1, 0].set_xlabel("time (s)")
            fig.suptitle(f"log {k}: residual, measured - identified")
            fig.tight_layout()
            fig.savefig(tmp / f"residuals_{k}.png", dpi=90)
            plt.close(fig)
        (tmp / "identification.json").write_text(json.dumps(result.to_dict(), indent=2) + "\n")
        (tmp / "params.toml").write_text(format_params(result.plant, "identified"))
    return folder


__all__ = ["write_report"]
