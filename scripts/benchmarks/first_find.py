"""The first ``brachiation-mj find`` after a fresh install, and every later one (goal <= 1 s
each).

Each call is a subprocess ``python -m brachiation_mj.cli find --json`` (the wall time of the
whole process, imports included) with ``$BRACHIATION_MJ_CACHE_DIR`` an empty folder: the first
call has no compiled solver and no plan on disk (it solves in CasADi's virtual machine while
the compiled solver is built in the background), the second finds the plan of the first
(``--figures`` is off: drawing Figs. 3-7 is not part of the answer). For each T (``--T auto``;
the default 0.7 s, on the grid of answers the paper's robot ships with; and 0.705 s outside the
window and 0.625 s inside it, both off that grid): the first call's wall time beside the same
call with the compiled solver already present (its warm baseline: the solve alone), and the
second call's beside the first (their ratio). The swing must be the same each time (effort to
1e-12 relative).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
GOAL_S = 1.0


def _find(cache: Path, out: Path, T: str, *extra: str) -> tuple[float, dict]:
    """Wall time (s) of one ``find`` subprocess and its JSON summary."""
    env = dict(os.environ, BRACHIATION_MJ_CACHE_DIR=str(cache))
    t0 = time.perf_counter()
    res = subprocess.run(
        [sys.executable, "-m", "brachiation_mj.cli", "find", "--T", T, "--json", "--out", str(out), *extra],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    return time.perf_counter() - t0, json.loads(res.stdout)


def _wait_for_compiled(cache: Path, timeout_s: float = 600.0) -> None:
    """Until the background build has written the compiled solver (or the timeout)."""
    root = cache / "collocation"
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if any(root.glob("*/meta.npz")) and not any(root.glob(".*.building")):
            return
        time.sleep(0.5)


def run(quick: bool) -> list[dict]:
    rows = []
    for T in ("auto",) if quick else ("auto", "0.7", "0.705", "0.625"):
        with tempfile.TemporaryDirectory() as tmp:
            tmp = Path(tmp)
            cold, first = _find(tmp / "fresh", tmp / "o1", T)
            again, second = _find(tmp / "fresh", tmp / "o2", T)
            _wait_for_compiled(tmp / "fresh")
            # the solve alone with the compiled solver present: no plan cached
            warm, third = _find(tmp / "fresh", tmp / "o3", T, "--no-plan-cache")
        same = all(
            abs(s["effort"] - first["effort"]) <= 1e-12 * abs(first["effort"])
            and s["T"] == first["T"]
            and s["feasible"] == first["feasible"]
            for s in (second, third)
        )
        rows.append(
            {
                "name": f"first find --T {T} after a fresh install (cleared cache), process wall",
                "value": cold,
                "unit": "s",
                "baseline_name": "the same find with the compiled solver present (no plan cached)",
                "baseline_value": warm,
                "ratio": cold / warm,
                "goal": f"<= {GOAL_S} s, same swing",
                "met": cold <= GOAL_S and same,
            }
        )
        rows.append(
            {
                "name": f"second find --T {T} (the plan of the first on disk), process wall",
                "value": again,
                "unit": "s",
                "baseline_name": "the first find",
                "baseline_value": cold,
                "ratio": again / cold,
                "goal": f"<= {GOAL_S} s, same swing, read from disk",
                "met": again <= GOAL_S and same and bool(second.get("cached")),
            }
        )
    return rows
