"""The feasibility atlas: for which swing times, bar spacings, heights, gears and payloads a
motor-feasible rest-to-rest swing exists, with which hand, at what effort.

Each point's verdict is the fixed-T solve's (``solve(T)``: motor-feasible by the one verdict
of every swing). The grid (:class:`~brachiation_mj.studies.atlas_store.Grid`) is split into
work units, one per line of the other axes (all T at one hand, spacing, height, gear and
payload: :func:`~brachiation_mj.studies.atlas_store.plan_units`), each solved on dask workers
by ``collocation.solve_line`` (:mod:`brachiation_mj.planning.collocation.line`: the problem's
branch, then outward in T from neighbours, then a second pass at the feasible region's edges)
as three tasks: the line's start, :func:`unit_start`, then its runs up and down in T from it,
:func:`unit_run`, side by side; each stored in the Zarr store as it finishes
(:class:`~brachiation_mj.studies.atlas_store.AtlasStore`): a second run computes only the
missing lines, an interrupted run loses no finished run. :mod:`.atlas_verify` re-solves a
share of a stored atlas to check its verdicts.

Robot and motor per point: the paper's robot carrying ``payload`` kg at the tip of its body
(:meth:`RobotParams.with_payload`), the paper's motor with gear ratio ``gear``
(``MotorParams.replace(gear_ratio=gear)``: stall torque and no-load speed at the joint scale
with it, the motor's own constants unchanged). A gap of spacing X and height DZ is a regular
staircase: the rear bar X behind and DZ below the holding bar, the front bar X ahead and DZ above.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from brachiation_mj.checks import Progress, check_nonnegative, report
from brachiation_mj.errors import ParameterError
from brachiation_mj.planning.overrides import with_overrides
from brachiation_mj.planning.swing_options import DOCK_TIME_S
from brachiation_mj.robot.params import PAPER_MOTOR, PAPER_ROBOT
from brachiation_mj.studies import engine
from brachiation_mj.studies.atlas_store import AtlasStore, Grid, WorkUnit, plan_units

if TYPE_CHECKING:  # pragma: no cover
    from brachiation_mj.planning.swing_options import SwingOptions

#: The default docking time (s) and envelope margin of the sweep (the planner's own defaults).
DEFAULT_OPTIONS: dict[str, float] = {"dock_time_s": DOCK_TIME_S, "margin": 0.0}

#: What each point stores (see atlas_store.VARIABLES).
POINT_KEYS: tuple[str, ...] = (
    "feasible",
    "effort",
    "envelope_margin_min_nm",
    "least_violation_nm",
    "status",
    "solve_time_s",
    "iterations",
)


def make_grid(
    *,
    hand=(1, 2),
    T,
    spacing,
    height=(0.0,),
    gear=(PAPER_MOTOR.gear_ratio,),
    payload=(0.0,),
    dock_time_s: float = DEFAULT_OPTIONS["dock_time_s"],
    margin: float = DEFAULT_OPTIONS["margin"],
) -> Grid:
    """A validated grid with the sweep's fixed options."""
    from brachiation_mj.planning.collocation import check_dock_time

    dock_time_s = check_dock_time(dock_time_s)
    margin = check_nonnegative("margin", margin)
    if margin >= 1.0:
        raise ParameterError(f"margin must be in [0, 1), got {margin!r}")
    axes = {
        name: _axis(name, values)
        for name, values in (
            ("hand", hand),
            ("T", T),
            ("spacing", spacing),
            ("height", height),
            ("gear", gear),
            ("payload", payload),
        )
    }
    axes["hand"] = tuple(
        int(h) if isinstance(h, (int, float, np.integer, np.floating)) and float(h).is_integer() else h
        for h in axes["hand"]
    )
    return Grid(**axes, options={"dock_time_s": dock_time_s, "margin": margin})


def _axis(name: str, values) -> tuple:
    """An axis's values as a tuple; ParameterError naming the axis for a lone value or a string."""
    if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
        raise ParameterError(f"the {name} axis must be a sequence of values (e.g. ({values!r},)), got {values!r}")
    return tuple(values)


def point_record(result: Any, solve_time_s: float | None = None) -> dict[str, Any]:
    """What the store keeps of one point (:data:`POINT_KEYS`) from a line's point
    (``SequencePoint``), a swing (``CollocationResult``) or a dict of them; the effort only where
    feasible. ``solve_time_s`` (s), if given, replaces the result's own time."""
    d = result.to_dict() if hasattr(result, "to_dict") else dict(result)
    out = {k: d.get(k) for k in POINT_KEYS}
    if out["effort"] is None:
        out["effort"] = d.get("effort_n2m2s")
    if not out["feasible"]:
        out["effort"] = None
    if solve_time_s is not None:
        out["solve_time_s"] = solve_time_s
    return out


def line_settings(unit: WorkUnit) -> dict[str, Any]:
    """The keyword arguments of ``collocation.solve_line`` for a unit's line."""
    opts = dict(unit.options)
    return dict(
        robot=PAPER_ROBOT.with_payload(unit.payload),
        motor=PAPER_MOTOR.replace(gear_ratio=unit.gear),
        hand=unit.hand,
        spacing=(unit.spacing, unit.spacing),
        height=(-unit.height, unit.height),
        dock_time_s=opts["dock_time_s"],
        margin=opts["margin"],
    )


def _unreachable(n: int, wall: float) -> list[dict[str, Any]]:
    return [
        {
            "feasible": False,
            "effort": None,
            "envelope_margin_min_nm": None,
            "least_violation_nm": None,
            "status": "unreachable_posture",
            "solve_time_s": wall,
            "iterations": 0,
        }
        for _ in range(n)
    ]


def solve_unit(unit: WorkUnit) -> list[dict[str, Any]]:
    """One work unit's points, by its line along its T values, in one task
    (``collocation.solve_line``; the sweep itself runs a line as :func:`unit_start` and two
    :func:`unit_run` tasks, with the same results)."""
    from brachiation_mj.planning import collocation

    t0 = time.perf_counter()
    try:
        results = collocation.solve_line(list(unit.T), **line_settings(unit))
    except ParameterError:  # no hanging posture reaches this gap: nothing to solve
        return _unreachable(unit.points, (time.perf_counter() - t0) / max(1, unit.points))
    return [point_record(r) for r in results]


def unit_start(unit: WorkUnit) -> Any:
    """A unit's line start (``collocation.line_start``: its problem's branch; runs on a worker), or the time (s) it
    took to find that no hanging posture reaches the unit's gap."""
    from brachiation_mj.planning import collocation

    t0 = time.perf_counter()
    try:
        return collocation.line_start(list(unit.T), **line_settings(unit))
    except ParameterError:  # no hanging posture reaches this gap: nothing to solve
        return time.perf_counter() - t0


def unit_run(unit: WorkUnit, start: Any, part: str) -> tuple[tuple[int, ...], list[dict[str, Any]]]:
    """One run of a unit's line from its start ``start`` (``collocation.solve_line_run``; runs
    on a worker): (the T indices it solved, increasing; their points, in that order)."""
    from brachiation_mj.planning import collocation

    if not isinstance(start, collocation.LineStart):  # unreachable: the first part reports every point
        if part != collocation.LINE_PARTS[0]:
            return (), []
        return unit.t_indices, _unreachable(unit.points, float(start) / max(1, unit.points))
    pts = collocation.solve_line_run(start, part)
    index = dict(zip(start.Ts, unit.t_indices))  # both increasing, one T each
    pairs = sorted(zip((index[T] for T in start.run(part)), (point_record(p) for p in pts)), key=lambda ip: ip[0])
    return tuple(i for i, _ in pairs), [r for _, r in pairs]


@dataclass(frozen=True)
class SweepResult:
    """What a sweep run did."""

    store: str
    points_total: int
    points_computed: int
    points_already_done: int
    units_computed: int
    wall_time_s: float
    engine: dict[str, Any]

    @property
    def points_per_s(self) -> float:
        """The points computed per second of wall time (0 when no time passed)."""
        return self.points_computed / self.wall_time_s if self.wall_time_s > 0 else 0.0

    def to_dict(self) -> dict[str, Any]:
        """The sweep's figures as JSON-ready values."""
        return {
            "store": self.store,
            "points_total": self.points_total,
            "points_computed": self.points_computed,
            "points_already_done": self.points_already_done,
            "units_computed": self.units_computed,
            "wall_time_s": self.wall_time_s,
            "points_per_s": self.points_per_s,
            "engine": self.engine,
        }


@dataclass(frozen=True)
class SweepOptions:
    """Where a sweep runs: on ``scheduler`` (an address; None: a local cluster of ``workers``,
    None: :func:`.engine.default_workers`), and whether it may ``overwrite`` a store of
    another grid."""

    scheduler: str | None = None
    workers: int | None = None
    overwrite: bool = False


def run_sweep(
    grid: Grid,
    out: str | Path,
    options: SweepOptions | None = None,
    *,
    progress: Progress | None = None,
    on_start: Callable[[engine.EngineInfo], None] | None = None,
    solver: Callable[[WorkUnit], list[dict[str, Any]]] | None = None,
    stages: tuple[Callable[..., Any], Callable[..., Any]] | None = None,
    **overrides: Any,
) -> SweepResult:
    """Compute the grid's missing points into the store ``out`` (created, or resumed).

    ``options`` a :class:`SweepOptions`, ``overrides`` its field names (``workers=2``).
    Each line runs as three tasks (:func:`.engine.run_staged`): its anchor (``stages[0]``,
    default :func:`unit_start`), then its two runs from the anchor (``stages[1]``, default
    :func:`unit_run`, up and down in T) side by side, each stored as it finishes. With
    ``solver`` (a function of a unit returning its points, e.g. :func:`solve_unit`), each line
    is one task of it instead. ``on_start(info)`` is called once the engine runs (the CLI prints
    the dashboard's address from it). ``progress(done, total, "points")`` counts points, the
    ones already stored included.
    """
    start = time.perf_counter()
    o = with_overrides(SweepOptions, options, overrides)
    scheduler, workers, overwrite = o.scheduler, o.workers, o.overwrite
    AtlasStore.check(out, grid, overwrite=overwrite)  # refuse another grid before starting anything
    with engine.client(scheduler, workers) as (cl, info):
        store = AtlasStore(out, grid, overwrite=overwrite)
        done_before = int(store.done().sum())
        if on_start is not None:
            on_start(info)
        units = plan_units(grid, info.workers, done=store.done())
        todo = sum(u.points for u in units)
        base = grid.size - todo

        def relay(done: int, total: int | None, what: str) -> None:
            report(progress, base + done, grid.size, what)

        if solver is not None:
            n = engine.run(
                solver, units, cl=cl, on_result=store.write, progress=relay, weight=lambda u: u.points, what="points"
            )
        else:
            from brachiation_mj.planning.collocation import LINE_PARTS

            def on_part(unit: WorkUnit, _part: str, result: tuple[tuple[int, ...], list[dict[str, Any]]]) -> None:
                t_indices, points = result
                if t_indices:
                    store.write(replace(unit, t_indices=t_indices, T=tuple(grid.T[i] for i in t_indices)), points)

            first, then = stages or (unit_start, unit_run)
            engine.run_staged(
                first,
                then,
                units,
                LINE_PARTS,
                cl=cl,
                on_result=on_part,
                progress=relay,
                weight=lambda r: len(r[0]),
                total=todo,
                what="points",
            )
            n = len(units)
        engine_info = info.to_dict()
    return SweepResult(
        store=str(out),
        points_total=grid.size,
        points_computed=todo,
        points_already_done=done_before,
        units_computed=n,
        wall_time_s=time.perf_counter() - start,
        engine=engine_info,
    )


@dataclass(frozen=True)
class SpacingPoint:
    """Whether any T admits a motor-feasible swing at one regular spacing (units in the names)."""

    hand: int
    gear: float
    payload_kg: float
    spacing_m: float
    feasible: bool
    T_s: float  # the least-effort swing's T (s), or the least-slack one's where infeasible
    effort_n2m2s: float | None
    least_violation_nm: float | None
    status: str

    def to_dict(self) -> dict[str, Any]:
        """The point as a dict of field name to value."""
        return dict(self.__dict__)


def spacing_study(
    *,
    hand=(1, 2),
    spacing,
    gear=(PAPER_MOTOR.gear_ratio,),
    payload=(0.0,),
    height: float = 0.0,
    options: SwingOptions | None = None,
    progress: Progress | None = None,
    **overrides: Any,
) -> list[SpacingPoint]:
    """For each hand, gear, payload and regular spacing: the least-effort swing with T free over
    the options' ``T_range`` (``collocation.least_effort_swing``, one line's anchor). A spacing is
    travelled by a regular ladder if that swing is motor-feasible for both hands. ``options``
    (a :class:`~brachiation_mj.planning.collocation.SwingOptions`) and ``overrides`` (its field
    names) give ``dock_time_s``, ``margin``, ``T_range``, ``knots`` and ``solver_cache``; the
    robot, motor and gap are the study's axes."""
    from brachiation_mj.planning import collocation
    from brachiation_mj.planning.swing_options import swing_options

    opts = swing_options(options, overrides)
    dock_time_s, margin, T_range = opts.dock_time_s, opts.margin, opts.T_range
    grid = make_grid(
        hand=hand, T=(1.0,), spacing=spacing, gear=gear, payload=payload, dock_time_s=dock_time_s, margin=margin
    )
    out: list[SpacingPoint] = []
    total = len(grid.hand) * len(grid.gear) * len(grid.payload) * len(grid.spacing)
    for h in grid.hand:
        for g in grid.gear:
            for m in grid.payload:
                robot, motor = PAPER_ROBOT.with_payload(m), PAPER_MOTOR.replace(gear_ratio=g)
                for x in grid.spacing:
                    try:
                        r = collocation.least_effort_swing(
                            T_range,
                            opts,
                            robot=robot,
                            motor=motor,
                            hand=h,
                            spacing=(x, x),
                            height=(-height, height),
                            dock_time_s=grid.options["dock_time_s"],
                            margin=grid.options["margin"],
                        )
                        p = SpacingPoint(
                            h,
                            g,
                            m,
                            x,
                            r.feasible,
                            r.T,
                            r.effort_n2m2s if r.feasible else None,
                            r.least_violation_nm,
                            r.status,
                        )
                    except ParameterError:  # no hanging posture reaches this gap
                        p = SpacingPoint(h, g, m, x, False, float("nan"), None, None, "unreachable_posture")
                    out.append(p)
                    report(progress, len(out), total, f"hand {h}, gear {g:g}, {x:.3f} m")
    return out


def spacing_ranges(points: list[SpacingPoint]) -> list[dict[str, Any]]:
    """Per gear and payload: the spacings each hand can swing, and those both can (a regular
    ladder), as (min, max) and count. Plain numbers for reports and JSON. A ladder's range
    needs both hands: where ``points`` hold one hand only, ``ladder_spacing_range_m`` and
    ``ladder_count`` are None (not known), not that hand's range."""
    rows = []
    keys = sorted({(p.gear, p.payload_kg) for p in points})
    for g, m in keys:
        sel = [p for p in points if p.gear == g and p.payload_kg == m]
        hands = sorted({p.hand for p in sel})
        ok = {h: {p.spacing_m for p in sel if p.hand == h and p.feasible} for h in hands}
        both = set.intersection(*ok.values()) if set(hands) == {1, 2} else None

        def rng(values):
            return [min(values), max(values)] if values else None

        rows.append(
            {
                "gear": g,
                "payload_kg": m,
                "hands": {h: {"spacing_range_m": rng(ok[h]), "count": len(ok[h])} for h in hands},
                "ladder_spacing_range_m": None if both is None else rng(both),
                "ladder_count": None if both is None else len(both),
                "spacings_tried": len({p.spacing_m for p in sel}),
            }
        )
    return rows
