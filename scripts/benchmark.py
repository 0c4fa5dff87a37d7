#!/usr/bin/env python
"""Speed benchmarks of brachiation_mj: every figure beside a baseline measured in the same run.

Each module in scripts/benchmarks/ defines ``run(quick: bool) -> list[dict]`` with keys name,
value, unit, baseline_name, baseline_value, ratio, goal, met. Usage:

    python scripts/benchmark.py [--quick] [--only NAME ...] [--json] [--results DIR] [--markdown FILE]

``--results DIR`` writes each benchmark's run to DIR/<name>.json (its command, the machine, the
date and its rows); ``--markdown FILE`` then writes the documentation's benchmarks page from
every results file in DIR (scripts/benchmarks_page.py).
"""

from __future__ import annotations

import argparse
import datetime
import importlib.util
import json
import os
import platform
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
HERE = Path(__file__).resolve().parent


def discover() -> dict[str, Path]:
    """The benchmarks: the modules of benchmarks/ that define ``run(quick=...)`` (the others, such
    as sysid.py and sysid_closed_loop.py, are studies run on their own with their own options)."""
    return {
        p.stem: p
        for p in sorted((HERE / "benchmarks").glob("*.py"))
        if not p.stem.startswith("_") and "\ndef run(" in p.read_text()
    }


def load(name: str, path: Path):
    spec = importlib.util.spec_from_file_location(f"benchmarks.{name}", path)
    module = importlib.util.module_from_spec(spec)
    assert spec.loader is not None
    spec.loader.exec_module(module)
    return module


def machine() -> dict:
    """The machine a run was measured on: cores and CPU model."""
    cpu = platform.processor() or None
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cores": os.cpu_count(), "cpu_model": cpu, "python": platform.python_version()}


def record(folder: Path, name: str, rows: list[dict], quick: bool) -> None:
    """One benchmark's run as DIR/<name>.json."""
    command = f"python scripts/benchmark.py --only {name}" + (" --quick" if quick else "")
    date = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    folder.mkdir(parents=True, exist_ok=True)
    text = json.dumps(
        {
            "benchmark": name,
            "command": command,
            "machine": machine(),
            "date": date,
            "rows": [{k: v for k, v in r.items() if k != "benchmark"} for r in rows],
        },
        indent=2,
    )
    tmp = folder / f".{name}.json.tmp"
    tmp.write_text(text + "\n")
    os.replace(tmp, folder / f"{name}.json")


def main(argv: list[str] | None = None) -> int:
    found = discover()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repetitions (a smoke run)")
    parser.add_argument("--only", nargs="+", choices=sorted(found), help="run only these benchmarks")
    parser.add_argument("--json", action="store_true", help="print one JSON list of the figures")
    parser.add_argument("--results", type=Path, help="write each benchmark's run to DIR/<name>.json")
    parser.add_argument(
        "--markdown",
        type=Path,
        metavar="FILE",
        help="write the benchmarks page from the results in --results DIR (default docs/benchmarks)",
    )
    args = parser.parse_args(argv)
    results = args.results or (HERE.parent / "docs" / "benchmarks" if args.markdown else None)
    rows = []
    for name in args.only or sorted(found):
        module = load(name, found[name])
        mine = module.run(quick=args.quick)
        if results is not None:
            record(results, name, mine, args.quick)
        for row in mine:
            rows.append({"benchmark": name, **row})
            if not args.json:
                ratio = row.get("ratio")
                print(
                    f"[{name}] {row['name']}: {row['value']:.4g} {row['unit']}  |  baseline "
                    f"{row['baseline_name']}: {row['baseline_value']:.4g}  |  ratio "
                    f"{'-' if ratio is None else format(ratio, '.3g')}  "
                    f"|  goal {row['goal']}: {'met' if row['met'] else 'NOT met'}",
                    flush=True,
                )
    if args.json:
        print(json.dumps(rows, indent=2))
    if args.markdown:
        sys.path.insert(0, str(HERE))
        import benchmarks_page

        benchmarks_page.write(benchmarks_page.render(benchmarks_page.load_results(results)), args.markdown)
    return 0 if all(r["met"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
