"""Planned swings kept on disk, so that a repeated traversal plans nothing.

:func:`plan` is :func:`brachiation_mj.planning.collocation.solve` behind a cache. An entry is
a directory ``<key>/`` holding ``trajectory.npz`` (:meth:`Trajectory.save`) and ``result.json``
(:meth:`CollocationResult.to_dict` plus the key's description). The key is a SHA-256 of
everything the plan depends on: robot and motor parameters, hand, spacings and heights, the T
rule (a number of seconds or ``"auto"``), the options (margin, knots, objective, dock time,
seed, guesses, T range) and the planner's code version (the text of every module that states
the problem or measures the result, and the MJCF the capsules are read from). Entries are
written atomically (a temporary directory renamed into place); an entry that cannot be read,
or whose stored description is not its key's, is removed and planned again, never trusted.

Location: ``$BRACHIATION_MJ_CACHE_DIR/plans`` if set, else ``$XDG_CACHE_HOME/brachiation_mj/plans``
(default ``~/.cache/brachiation_mj/plans``).
"""

from __future__ import annotations

import hashlib
import importlib
import json
import shutil
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from brachiation_mj.atomic import cache_dir
from brachiation_mj.atomic import cache_entry
from brachiation_mj.errors import ParameterError
from brachiation_mj.planning.trajectory import Trajectory
from brachiation_mj.robot.params import PAPER_MOTOR, PAPER_ROBOT, SWING_TIME, MotorParams, RobotParams

#: Bumped whenever the layout of an entry changes.
FORMAT_VERSION: int = 1
#: The routes :func:`plan_near` tries, in order (part of its keys: a new order plans again).
NEAR_ROUTES: tuple[str, ...] = ("near", "continuation", "anchor")
#: The modules whose text is the planner's code version.
PLANNER_MODULES: tuple[str, ...] = (
    "planning.collocation.problem", "planning.collocation.search", "planning.collocation.sequence",
    "planning.collocation.clearance", "planning.collocation.symbolic", "planning.collocation.resample",
    "planning.gaps", "planning.metrics", "planning.trajectory", "robot.dynamics", "robot.kinematics",
    "robot.motor", "robot.params", "robot.postures", "mjcf.hands", "mjcf.ladder", "mjcf.loader",
)


def cache_root() -> Path:
    """The directory of the plan entries (not created here)."""
    return cache_dir("plans")


def code_version() -> str:
    """SHA-256 (hex, 16) of the planner's sources and the robot's MJCF."""
    h = hashlib.sha256()
    for name in PLANNER_MODULES:
        h.update(Path(importlib.import_module(f"brachiation_mj.{name}").__file__).read_bytes())
    from brachiation_mj.mjcf import loader

    for name in (loader.SCENE_FILE, loader.ROBOT_FILE):
        h.update((loader.asset_dir() / name).read_bytes())
    return h.hexdigest()[:16]


def describe(T, *, robot: RobotParams, motor: MotorParams, hand: int, spacing, height, options: dict[str, Any],
             tilt=0.0) -> dict[str, Any]:
    """The description a key hashes (JSON-ready)."""
    from brachiation_mj.planning.gaps import swing_gap

    gap = swing_gap(hand, spacing, height, robot, tilt)
    if isinstance(T, str):
        if T.strip().lower() != "auto":
            raise ParameterError(f"T must be a number of seconds or 'auto', got {T!r}")
        rule: Any = "auto"
    else:
        from brachiation_mj.planning.collocation import check_swing_time

        # any T > 0, as solve takes (ParameterError naming it otherwise), to 1e-12 s: a T one
        # rounding away from another is the same plan
        rule = round(check_swing_time(T), 12)
    return {"format": FORMAT_VERSION, "code": code_version(), "robot": robot.to_dict(),
            "motor": motor.to_dict(), "gap": gap.to_dict(), "T": rule,
            "options": {k: options[k] for k in sorted(options)}}


def keyed_options(options: dict[str, Any]) -> dict[str, Any]:
    """``solve``'s options as the key sees them: every default filled in (so that giving a
    default explicitly is the same plan); ``solver_cache`` left out (the result does not depend
    on it). ParameterError for an unknown option."""
    from brachiation_mj.planning import collocation

    allowed = {"margin", "knots", "objective", "dock_time_s", "seed", "guesses", "T_range", "solver_cache"}
    unknown = set(options) - allowed
    if unknown:
        raise ParameterError(f"unknown planning option(s): {sorted(unknown)}")
    keyed = {"margin": 0.0, "knots": collocation.DEFAULT_KNOTS, "objective": "l2",
             "dock_time_s": collocation.DOCK_TIME_S, "seed": 0, "guesses": 4,
             "T_range": list(collocation.T_SEARCH_RANGE)}
    keyed.update({k: (list(v) if k == "T_range" else v) for k, v in options.items() if k != "solver_cache"})
    return keyed


def key_for(T: float | str = SWING_TIME, *, robot: RobotParams = PAPER_ROBOT, motor: MotorParams = PAPER_MOTOR,
            hand: int = 2, spacing=None, height=0.0, tilt=0.0, **options: Any) -> str:
    """The key :func:`plan` would file these arguments under (nothing planned)."""
    return plan_key(describe(T, robot=robot, motor=motor, hand=hand, spacing=spacing, height=height,
                             options=keyed_options(options), tilt=tilt))


def plan_key(description: dict[str, Any]) -> str:
    return hashlib.sha256(json.dumps(description, sort_keys=True, default=repr).encode()).hexdigest()[:32]


@dataclass(frozen=True)
class Plan:
    """A planned swing from :func:`plan`: its trajectory, its figures (``CollocationResult.to_dict``),
    whether it came from the cache, and the wall time spent here (s)."""

    trajectory: Trajectory
    figures: dict[str, Any]
    cached: bool
    plan_time_s: float
    key: str
    path: Path | None

    @property
    def feasible(self) -> bool:
        return bool(self.figures["feasible"])

    @property
    def T(self) -> float:
        return float(self.figures["T"])

    @property
    def effort_n2m2s(self) -> float:
        return float(self.figures["effort"])


def _load(path: Path, description: dict[str, Any]) -> tuple[Trajectory, dict[str, Any]] | None:
    if not path.exists():
        return None
    try:
        stored = json.loads((path / "result.json").read_text())
        if stored.get("description") != json.loads(json.dumps(description, default=repr)):
            raise ValueError("description mismatch")
        traj = Trajectory.load(path / "trajectory.npz")
        figures = stored["figures"]
        if abs(traj.T - float(figures["T"])) > 1e-9:
            raise ValueError("T mismatch")
        return traj, figures
    except Exception:  # noqa: BLE001 - any unreadable entry is planned again
        shutil.rmtree(path, ignore_errors=True)
        return None


def _store(path: Path, trajectory: Trajectory, description: dict[str, Any], figures: dict[str, Any]) -> Path:
    """Write an entry atomically (a temporary directory renamed into place; an entry another
    process published first is kept, :func:`~brachiation_mj.atomic.cache_entry`); returns ``path``."""
    with cache_entry(path) as tmp:
        trajectory.save(tmp / "trajectory.npz")
        (tmp / "result.json").write_text(json.dumps({"description": description, "figures": figures},
                                                    default=float, indent=1))
    return path


def plan(
    T: float | str = SWING_TIME,
    *,
    robot: RobotParams = PAPER_ROBOT,
    motor: MotorParams = PAPER_MOTOR,
    hand: int = 2,
    spacing=None,
    height=0.0,
    tilt=0.0,
    cache: bool = True,
    **options: Any,
) -> Plan:
    """:func:`~brachiation_mj.planning.collocation.solve` (same arguments; ``options`` are its
    keyword options: margin, knots, objective, dock_time_s, seed, guesses, T_range,
    solver_cache) behind the disk cache. ``cache=False`` plans and stores nothing."""
    from brachiation_mj.planning import collocation

    t0 = time.perf_counter()
    description = describe(T, robot=robot, motor=motor, hand=hand, spacing=spacing, height=height,
                           options=keyed_options(options), tilt=tilt)
    key = plan_key(description)
    path = cache_root() / key
    if cache:
        hit = _load(path, description)
        if hit is not None:
            return Plan(hit[0], hit[1], True, time.perf_counter() - t0, key, path)
    kwargs = dict(options)
    if "T_range" in kwargs:
        kwargs["T_range"] = tuple(kwargs["T_range"])
    res = collocation.solve(T, robot=robot, motor=motor, hand=hand, spacing=spacing, height=height, tilt=tilt,
                            **kwargs)
    figures = res.to_dict()
    stored_path = _store(path, res.trajectory, description, figures) if cache else None
    return Plan(res.trajectory, figures, False, time.perf_counter() - t0, key, stored_path)


def plan_near(
    start: Trajectory,
    start_key: str,
    *,
    robot: RobotParams = PAPER_ROBOT,
    motor: MotorParams = PAPER_MOTOR,
    hand: int = 2,
    spacing=None,
    height=0.0,
    tilt=0.0,
    cache: bool = True,
    **options: Any,
) -> Plan:
    """The least-effort swing of ``hand`` across a gap, from ``start`` (the trajectory of a plan
    of the same hand across a neighbouring gap, e.g. the regular one; ``start_key`` its key,
    :func:`key_for`), by the first of :data:`NEAR_ROUTES` that reaches a motor-feasible swing:

    1. ``near``: :func:`~brachiation_mj.planning.collocation.solve_near` (T free from
       ``start``, then T rounded to DT; two solves, no window search);
    2. ``continuation``: :func:`~brachiation_mj.planning.collocation.solve_by_continuation`
       (the bars moved from ``start``'s gap to this one in steps, each warm from the last:
       the branch followed where one jump leaves it; at most ``GAP_MAX_SOLVES`` solves);
    3. ``anchor``: the gap's own least-effort swing with T free
       (``collocation.least_effort_swing``, a cold start as ``solve(T="auto")``'s; no window
       search, whose multi-start least violation can take minutes), saved as in 1.

    Where the anchor cannot be saved at whole DT steps it is the result at its own T (sampled
    at T / ceil(T / DT)), and where none is feasible the anchor, infeasible (its figures say how
    far).
    Behind the disk cache like :func:`plan` (the key adds ``start_key`` and the routes;
    ``options`` as there; ``seed`` and ``guesses`` do not enter). ``figures["method"]``:
    ``near``, ``continuation``, ``anchor``, ``anchor (T off the DT grid)`` or ``anchor (infeasible)``."""
    from brachiation_mj.planning import collocation

    t0 = time.perf_counter()
    keyed = keyed_options(options)
    description = describe("auto", robot=robot, motor=motor, hand=hand, spacing=spacing, height=height,
                           options=keyed, tilt=tilt)
    description["start"] = str(start_key)
    description["routes"] = list(NEAR_ROUTES)
    key = plan_key(description)
    path = cache_root() / key
    if cache:
        hit = _load(path, description)
        if hit is not None:
            return Plan(hit[0], hit[1], True, time.perf_counter() - t0, key, path)
    kwargs = {k: v for k, v in options.items() if k not in ("seed", "guesses")}
    if "T_range" in kwargs:
        kwargs["T_range"] = tuple(kwargs["T_range"])
    gap = dict(robot=robot, motor=motor, hand=hand, spacing=spacing, height=height, tilt=tilt)
    res = collocation.solve_near(start, **gap, **kwargs)
    method = "near"
    if res is None:  # the same branch followed in small steps of the gap's geometry
        res = collocation.solve_by_continuation(start, **gap, **kwargs)
        method = "continuation"
    if res is None:  # the gap's own least-effort swing, from a cold start (as solve("auto") starts)
        anchor_kw = {k: v for k, v in kwargs.items() if k in ("margin", "knots", "dock_time_s", "solver_cache")}
        anchor = collocation.least_effort_swing(tuple(kwargs.get("T_range", collocation.T_SEARCH_RANGE)),
                                                **gap, **anchor_kw)
        method = "anchor"
        res = collocation.solve_near(anchor.trajectory, **gap, **kwargs) if anchor.feasible else None
        if res is None:  # the anchor itself: feasible at its own T (off the DT grid), or how far
            res = anchor
            method = "anchor (T off the DT grid)" if anchor.feasible else "anchor (infeasible)"
    figures = {**res.to_dict(), "method": method, "wall_time_s": time.perf_counter() - t0}
    stored_path = _store(path, res.trajectory, description, figures) if cache else None
    return Plan(res.trajectory, figures, False, time.perf_counter() - t0, key, stored_path)


__all__ = ["FORMAT_VERSION", "NEAR_ROUTES", "PLANNER_MODULES", "Plan", "cache_root", "code_version", "describe",
           "key_for", "keyed_options", "plan", "plan_key", "plan_near"]
