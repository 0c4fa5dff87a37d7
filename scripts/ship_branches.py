"""Write the branches that ship with the package: the paper's robot at the default swing options,
hands 1 and 2, docking on and off (:data:`brachiation_mj.planning.collocation.branch.SHIPPED`).

Each is computed afresh (a window search,
:func:`brachiation_mj.planning.collocation.branch.compute`, then the fixed-T answers on
:data:`~brachiation_mj.planning.collocation.branch.ANSWER_TIMES`,
:func:`brachiation_mj.planning.collocation.fixed_time.answer_grid`) in an empty cache and
written to ``brachiation_mj/planning/collocation/branches/<key>.npz``; the files of other keys
there are removed. Run it after a change to the problem's statement or to the modules of
:data:`~brachiation_mj.planning.collocation.branch.BRANCH_MODULES`:
``tests/planning/test_branch.py`` fails until the shipped branches are the current ones.

    python scripts/ship_branches.py
"""

from __future__ import annotations

import dataclasses
import os
import sys
import tempfile


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["BRACHIATION_MJ_CACHE_DIR"] = tmp
        from brachiation_mj.planning.collocation import branch
        from brachiation_mj.planning.collocation.fixed_time import answer_grid
        from brachiation_mj.planning.collocation.swing_problem import swing_problem

        out = branch.shipped_root()
        out.mkdir(exist_ok=True)
        keep = set()
        for options in branch.SHIPPED:
            prob, margin, seed, guesses, T_range = swing_problem(**options, solver_cache="build")
            key = branch.branch_key(prob, margin, T_range, seed, guesses)
            found = branch.compute(prob, margin, seed, guesses, T_range, lambda _m: None)
            found = dataclasses.replace(found, answers=answer_grid(prob, found, margin, guesses, seed))
            branch.save(out / f"{key}.npz", found)
            keep.add(f"{key}.npz")
            print(
                f"{options}: window {found.window}, "
                f"{sum(a['mode'] == 'effort' for a in found.answers.values())} of {len(found.answers)} "
                "answers feasible, "
                f"{(out / f'{key}.npz').stat().st_size / 1e3:.0f} kB",
                file=sys.stderr,
            )
        for stale in out.glob("*.npz"):
            if stale.name not in keep:
                stale.unlink()
    return 0


if __name__ == "__main__":
    sys.exit(main())
