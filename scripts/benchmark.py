#!/usr/bin/env python
"""Speed benchmarks of brachiation_mj: every figure beside a baseline measured in the same run.

Each module in scripts/benchmarks/ defines ``run(quick: bool) -> list[dict]`` with keys name,
value, unit, baseline_name, baseline_value, ratio, goal, met. Usage:

    python scripts/benchmark.py [--quick] [--only NAME ...] [--json]
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
HERE = Path(__file__).resolve().parent


def discover() -> dict[str, Path]:
    return {p.stem: p for p in sorted((HERE / "benchmarks").glob("*.py")) if not p.stem.startswith("_")}


def load(name: str, path: Path):
    spec = importlib.util.spec_from_file_location(f"benchmarks.{name}", path)
    module = importlib.util.module_from_spec(spec)
    assert spec.loader is not None
    spec.loader.exec_module(module)
    return module


def main(argv: list[str] | None = None) -> int:
    found = discover()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repetitions (a smoke run)")
    parser.add_argument("--only", nargs="+", choices=sorted(found), help="run only these benchmarks")
    parser.add_argument("--json", action="store_true", help="print one JSON list of the figures")
    args = parser.parse_args(argv)
    rows = []
    for name in args.only or sorted(found):
        module = load(name, found[name])
        for row in module.run(quick=args.quick):
            rows.append({"benchmark": name, **row})
            if not args.json:
                print(
                    f"[{name}] {row['name']}: {row['value']:.4g} {row['unit']}  |  baseline "
                    f"{row['baseline_name']}: {row['baseline_value']:.4g}  |  ratio {row['ratio']:.3g}  "
                    f"|  goal {row['goal']}: {'met' if row['met'] else 'NOT met'}",
                    flush=True,
                )
    if args.json:
        print(json.dumps(rows, indent=2))
    return 0 if all(r["met"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
