"""A self-check of a stored atlas: a seeded random share of its points re-solved alone, with
more starts, and every verdict that changes.

Each point drawn (:func:`verify_atlas`; ``fraction`` of the points solved, drawn by ``seed``
without repeats) is solved as ``solve(T)`` solves it alone (:func:`~brachiation_mj.planning.
collocation.fixed_time.solve_fixed`, from its problem's branch) with :data:`VERIFY_GUESSES`
starting guesses, and its verdict compared with the stored one. The atlas reaches its verdicts
from neighbours along T and a second pass at the feasible region's edges
(:mod:`brachiation_mj.planning.collocation.line`); a change says that a point's stored verdict
is not what the fixed-T solve answers. Nothing is written into the store unless asked
(``update``: each changed point is stored as re-solved).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from brachiation_mj.checks import Progress, check_number, check_seed, report
from brachiation_mj.studies.atlas_store import AXES, STATUS_CODES, AtlasStore, Grid, WorkUnit, open_dataset

#: Starting guesses of each re-solve (the fixed-T solve's multi-start).
VERIFY_GUESSES: int = 8


def check_fraction(value: Any) -> float:
    """The share of points to re-solve: a number in [0, 1] (ParameterError naming it otherwise)."""
    return check_number("the --verify fraction", value, low=0.0, high=1.0)


@dataclass(frozen=True)
class VerifyChange:
    """A point whose verdict changed when re-solved: its axis values, the stored and the new
    verdict, and the new solve's figures (units in the names)."""

    point: dict[str, float]
    stored_feasible: bool
    feasible: bool
    stored_effort_n2m2s: float | None
    effort_n2m2s: float | None
    envelope_margin_min_nm: float
    least_violation_nm: float | None
    status: str

    def to_dict(self) -> dict[str, Any]:
        """The change as JSON-ready values."""
        return dict(self.__dict__)


@dataclass(frozen=True)
class VerifyResult:
    """What a verification did: the store, the share and seed asked, how many points were
    solved in the store and re-solved here, each change, the wall time (s) and whether the
    changes were written into the store."""

    store: str
    fraction: float
    seed: int
    guesses: int
    points_solved: int
    points_checked: int
    changes: tuple[VerifyChange, ...]
    wall_time_s: float
    written: bool

    def to_dict(self) -> dict[str, Any]:
        """The verification as JSON-ready values."""
        d = dict(self.__dict__)
        d["changes"] = [c.to_dict() for c in self.changes]
        d["changed"] = len(self.changes)
        return d


def _finite(v: Any) -> float | None:
    return None if v is None or not math.isfinite(float(v)) else float(v)


def verify_atlas(
    path: str | Path,
    fraction: float,
    seed: int = 0,
    *,
    update: bool = False,
    progress: Progress | None = None,
) -> VerifyResult:
    """Re-solve a seeded random share ``fraction`` (in [0, 1]; at least one point if > 0) of
    the solved points of the atlas at ``path`` (module doc) and report every verdict that
    changes; ``update``: store each changed point as re-solved. ``progress(done, total, what)``
    after each point."""
    from brachiation_mj.planning.collocation.branch import branch, remember
    from brachiation_mj.planning.collocation.fixed_time import solve_fixed
    from brachiation_mj.planning.collocation.sequence import problem_of
    from brachiation_mj.planning.swing_options import swing_options
    from brachiation_mj.studies.atlas import line_settings, point_record

    t_start = time.perf_counter()
    fraction = check_fraction(fraction)
    seed = check_seed("seed", seed)
    ds = open_dataset(path)
    grid = Grid.from_dict(ds.attrs["grid"])
    solved = ds["done"].values & (ds["status"].values != STATUS_CODES.index("unreachable_posture"))
    where = np.argwhere(solved)  # rows of indices in the order of AXES
    k = 0 if fraction == 0.0 else min(len(where), int(math.ceil(fraction * len(where) - 1e-9)))
    rng = np.random.default_rng(seed)
    picked = sorted(map(tuple, where[rng.choice(len(where), size=k, replace=False)])) if k else []
    options = tuple(sorted(grid.options.items()))
    changes: list[VerifyChange] = []
    store = AtlasStore(path, grid) if update else None
    for n, idx in enumerate(picked):
        ih, it, ix, iz, ig, ip = (int(i) for i in idx)
        unit = WorkUnit(
            index=(ih, ix, iz, ig, ip),
            t_indices=(it,),
            hand=grid.hand[ih],
            spacing=grid.spacing[ix],
            height=grid.height[iz],
            gear=grid.gear[ig],
            payload=grid.payload[ip],
            T=(grid.T[it],),
            options=options,
        )
        opts = swing_options(None, line_settings(unit))
        prob = problem_of(opts)
        # the line's branch; where its T-free solve converged, its window search used no
        # starting guesses, so it is the branch of the re-solve's guesses too
        known = branch(prob, opts.margin, opts.seed, opts.guesses, opts.T_range)
        if known.anchor is not None:
            remember(prob, opts.margin, opts.seed, VERIFY_GUESSES, opts.T_range, known)
        t0 = time.perf_counter()
        T = grid.T[it]
        res, _ = solve_fixed(prob, T, opts.margin, VERIFY_GUESSES, opts.seed, lambda _m: None, t0, opts.T_range)
        stored = bool(ds["feasible"].values[idx])
        if res.feasible != stored:
            changes.append(
                VerifyChange(
                    point={a: float(getattr(grid, a)[i]) for a, i in zip(AXES, idx)},
                    stored_feasible=stored,
                    feasible=res.feasible,
                    stored_effort_n2m2s=_finite(ds["effort"].values[idx]),
                    effort_n2m2s=res.effort_n2m2s if res.feasible else None,
                    envelope_margin_min_nm=res.envelope_margin_min_nm,
                    least_violation_nm=None if res.feasible else res.least_violation_nm,
                    status=res.status,
                )
            )
            if store is not None:
                store.write(unit, [point_record(res, time.perf_counter() - t0)])
        verdict = "feasible" if res.feasible else "infeasible"
        report(progress, n + 1, len(picked), f"hand {unit.hand}, T={T:.3f} s, {unit.spacing:.3f} m: {verdict}")
    return VerifyResult(
        store=str(path),
        fraction=fraction,
        seed=seed,
        guesses=VERIFY_GUESSES,
        points_solved=len(where),
        points_checked=len(picked),
        changes=tuple(changes),
        wall_time_s=time.perf_counter() - t_start,
        written=bool(update and changes),
    )


__all__ = ["VERIFY_GUESSES", "VerifyChange", "VerifyResult", "check_fraction", "verify_atlas"]
