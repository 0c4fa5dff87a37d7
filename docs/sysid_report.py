"""Render docs/sysid_traces.png and docs/sysid_residuals.png: the identification report of the
guide's example (docs/guide/sysid.md), from an excitation to an identified parameter file.

    python docs/sysid_report.py [WORKDIR]

runs, in WORKDIR (default a temporary folder), the guide's commands: ``excite`` (4 s, one
candidate), ``record`` of a robot off the paper's (the realistic scenario's sensing and model
draw), ``identify`` with the link-1 mass weighed as the prior and ``--report``; then copies the
report's first traces and residual figures here.
"""

import shutil
import sys
import tempfile
from pathlib import Path

from brachiation_mj.cli.main import main

TRUTH = "[robot]\nm1 = 0.52\na2 = 0.06\nI3 = 0.0033\nmu1 = 0.007\n[motor.U3]\nstall_torque_motor = 0.048\n"
PRIOR = "[robot]\nm1 = 0.52\n"


def run(work: Path) -> None:
    (work / "truth.toml").write_text(TRUTH + "[sensing]\ndelay = 0.005\n")
    (work / "prior.toml").write_text(PRIOR)

    def f(name: str) -> str:
        return str(work / name)

    for argv in (
        ["excite", "--out", f("excite.csv"), "--duration", "4", "--candidates", "1"],
        ["record", f("excite.csv"), "--out", f("log.csv"), "--plant", f("truth.toml"), "--scenario", "realistic"],
        ["identify", f("log.csv"), "--prior", f("prior.toml"), "--out", f("robot.toml"), "--report", f("report")],
    ):
        if main(argv):
            raise SystemExit(f"failed: brachiation-mj {' '.join(argv)}")
    here = Path(__file__).resolve().parent
    shutil.copyfile(work / "report" / "traces_0.png", here / "sysid_traces.png")
    shutil.copyfile(work / "report" / "residuals_0.png", here / "sysid_residuals.png")


if __name__ == "__main__":
    if len(sys.argv) > 1:
        run(Path(sys.argv[1]))
    else:
        with tempfile.TemporaryDirectory() as tmp:
            run(Path(tmp))
