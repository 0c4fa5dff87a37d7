#!/usr/bin/env python
"""The documentation's benchmarks page, written from the benchmarks' JSON results.

Each results file (``docs/benchmarks/*.json``, written by ``scripts/benchmark.py --results DIR``)
holds one benchmark's run: its command, the machine (cores, CPU model), the date (UTC) and its
rows (name, value, unit, baseline_name, baseline_value, ratio, goal, met). The page is one table
of every figure, each with the command that measures it, the machine, the date and the ratio to
its same-run baseline. Usage:

    python scripts/benchmarks_page.py [--results docs/benchmarks] [--out docs/benchmarks.md]
"""

from __future__ import annotations

import argparse
import ast
import json
import os
import re
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "benchmarks"
BENCHMARKS = ROOT / "scripts" / "benchmarks"
PAGE = ROOT / "docs" / "benchmarks.md"

HEADER = """# Benchmarks

Every performance and success figure of the package, in one table: what was measured, the
command that measures it, the machine, the date, and the ratio to a baseline measured in the
same run (the machine's own speed drifts between runs, so a figure is read against its
baseline). Guide pages link here instead of repeating the numbers.

This page is generated from the benchmarks' results (`docs/benchmarks/*.json`) by
`python scripts/benchmark.py --results docs/benchmarks --markdown docs/benchmarks.md` (which
runs the benchmarks first) or `python scripts/benchmarks_page.py` (the page alone). Do not edit
it by hand: [contributing](contributing.md#re-measuring-a-figure) says how a figure is
re-measured.

## How to read a figure

- **Against its baseline.** A machine's speed drifts between runs, and on a shared machine from
  one minute to the next, by more than most effects measured here. Each benchmark therefore
  measures a baseline in the same run, on the same machine (the same work done another way:
  dm_control's own `env.step`, a plain Python loop, the same points solved cold), and the
  ratio is the figure to compare between runs. Several benchmarks interleave the two sides
  (A B B A, or alternating slices) so that a drift weighs both alike.
- **As a lower bound.** Other jobs on the machine stretch wall time, not the work done; the
  benchmarks that run long report the load average at their start and end with their rows.
- **With its goal.** `met` says whether this run met the goal; a goal missed on a slow run and
  met at the machine's full speed shows as a ratio close to its other runs'.
- **With its date and machine.** Each row is one run: the command, the machine's cores and
  CPU model, and the date (UTC) are those of that run. A benchmark not listed in the table has
  no results in `docs/benchmarks/` yet: its command measures it.
"""


def _number(x) -> str:
    if x is None:
        return ""
    if isinstance(x, str):
        return x
    x = float(x)
    if x != 0 and (abs(x) >= 1e5 or abs(x) < 1e-3):
        return f"{x:.3g}"
    return f"{x:,.4g}" if abs(x) >= 1000 else f"{x:.4g}"


def _cell(text) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def load_results(folder: Path) -> list[dict]:
    """Every results file in ``folder``, in name order."""
    return [json.loads(p.read_text()) for p in sorted(Path(folder).glob("*.json"))]


def descriptions(folder: Path = BENCHMARKS) -> dict[str, str]:
    """Each benchmark's first docstring paragraph (what it measures), by name, in name order: the
    modules of ``folder`` that define ``run`` (what ``scripts/benchmark.py`` runs)."""
    out = {}
    for path in sorted(Path(folder).glob("*.py")):
        tree = ast.parse(path.read_text())
        if path.stem.startswith("_") or not any(
            isinstance(node, ast.FunctionDef) and node.name == "run" for node in tree.body
        ):
            continue
        doc = ast.get_docstring(tree) or ""
        first = " ".join(doc.split("\n\n")[0].split())
        out[path.stem] = re.sub(r"``(.+?)``", r"`\1`", first)  # reStructuredText literals as Markdown's
    return out


def machine_label(machine: dict) -> str:
    cores = machine.get("cores")
    cpu = machine.get("cpu_model") or "CPU not recorded"
    return f"{cores} cores, {cpu}" if cores else cpu


def render(results: list[dict]) -> str:
    """The page's Markdown."""
    lines = [
        HEADER,
        "| benchmark | figure | value | baseline (same run) | ratio | goal | met | command | machine | date |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for result in results:
        for row in result["rows"]:
            baseline = ""
            if row.get("baseline_name"):
                baseline = f"{_cell(row['baseline_name'])}: {_number(row.get('baseline_value'))}"
            value = f"{_number(row['value'])} {row.get('unit', '')}".strip()
            ratio = _number(row.get("ratio")) if row.get("ratio") is not None else ""
            met = {True: "yes", False: "**no**", None: ""}[row.get("met")]
            lines.append(
                f"| {result['benchmark']} | {_cell(row['name'])} | {_cell(value)} | {baseline} | {ratio} "
                f"| {_cell(row.get('goal', ''))} | {met} | `{_cell(result['command'])}` "
                f"| {_cell(machine_label(result.get('machine', {})))} | {result.get('date', '')} |"
            )
    measured = {r["benchmark"] for r in results}
    lines += ["", "## What each benchmark measures", ""]
    lines += ["Each benchmark's own description (`scripts/benchmarks/<name>.py` says more).", ""]
    for name, text in descriptions().items():
        command = f"`python scripts/benchmark.py --only {name}`"
        status = "" if name in measured else " (no results on this page yet)"
        lines.append(f"- **{name}**{status}: {_cell(text)} {command}")
    notes = [r for r in results if r.get("note")]
    if notes:
        lines += ["", "## Notes", ""]
        lines += [f"- **{r['benchmark']}**: {_cell(r['note'])}" for r in notes]
    return "\n".join(lines) + "\n"


def write(text: str, path: Path) -> None:
    """``text`` into ``path`` atomically."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.chmod(tmp, 0o644)
    os.replace(tmp, path)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--results", type=Path, default=RESULTS, help="folder of results JSON (default docs/benchmarks)"
    )
    parser.add_argument("--out", type=Path, default=PAGE, help="the page to write (default docs/benchmarks.md)")
    parser.add_argument("--check", action="store_true", help="write nothing; exit 1 if the page differs")
    args = parser.parse_args(argv)
    text = render(load_results(args.results))
    if args.check:
        same = args.out.is_file() and args.out.read_text() == text
        if not same:
            print(
                f"{args.out} is not the page of {args.results}: run python scripts/benchmarks_page.py", file=sys.stderr
            )
        return 0 if same else 1
    write(text, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
