"""Planned swings kept on disk, so that a repeated traversal plans nothing.

:func:`plan` is :func:`brachiation_mj.planning.collocation.solve` behind a cache. An entry is
a directory ``<key>/`` holding ``trajectory.npz`` (:meth:`Trajectory.save`) and ``result.json``
(:meth:`CollocationResult.to_dict` plus the key's description). The key is a SHA-256 of
everything the plan depends on: robot and motor parameters, hand, spacings and heights, the T
rule (a number of seconds or ``"auto"``), the other options of its
:class:`~brachiation_mj.planning.collocation.SwingOptions` (margin, knots, objective, dock time,
seed, guesses, T range; not the solver cache, on which the swing does not depend) and the
planner's code version (the text of every module that states
the problem or measures the result, and the MJCF the capsules are read from). Entries are
written atomically (a temporary directory renamed into place); an entry that cannot be read,
or whose stored description is not its key's, is removed and planned again, never trusted.

Location: ``$BRACHIATION_MJ_CACHE_DIR/plans`` if set, else ``$XDG_CACHE_HOME/brachiation_mj/plans``
(default ``~/.cache/brachiation_mj/plans``).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from brachiation_mj.atomic import cache_dir, cache_entry
from brachiation_mj.checks import Progress
from brachiation_mj.errors import ParameterError
from brachiation_mj.planning.swing_options import (
    SwingOptions,
    check_swing_time,
    swing_options,
)
from brachiation_mj.planning.trajectory import Trajectory
from brachiation_mj.robot.params import SWING_TIME

#: Bumped whenever the layout of an entry changes.
FORMAT_VERSION: int = 1
#: The routes :func:`plan_near` tries, in order (part of its keys: a new order plans again).
NEAR_ROUTES: tuple[str, ...] = ("near", "continuation", "anchor")
#: The modules whose text is the planner's code version.
PLANNER_MODULES: tuple[str, ...] = (
    "planning.swing_options",
    "planning.collocation.spec",
    "planning.collocation.problem",
    "planning.collocation.result",
    "planning.collocation.fixed_time",
    "planning.collocation.window",
    "planning.collocation.search",
    "planning.collocation.continuation",
    "planning.collocation.sequence",
    "planning.collocation.clearance",
    "planning.collocation.symbolic",
    "planning.collocation.resample",
    "planning.gaps",
    "planning.metrics",
    "planning.trajectory",
    "robot.dynamics",
    "robot.kinematics",
    "robot.motor",
    "robot.params",
    "robot.postures",
    "mjcf.hands",
    "mjcf.ladder",
    "mjcf.loader",
)
#: The options of :class:`SwingOptions` that are not in a key: the gap's (in the key as the
#: gap), the robot's and motor's (in it as their parameters), and the solver cache's.
UNKEYED_OPTIONS: tuple[str, ...] = ("robot", "motor", "hand", "spacing", "height", "tilt", "solver_cache")


def cache_root() -> Path:
    """The directory of the plan entries (not created here)."""
    return cache_dir("plans")


def code_version() -> str:
    """SHA-256 (hex, 16) of the planner's sources and the robot's MJCF (read as files:
    nothing is imported but the MJCF's loader)."""
    h = hashlib.sha256()
    package = Path(__file__).resolve().parents[1]
    for name in PLANNER_MODULES:
        h.update((package / (name.replace(".", "/") + ".py")).read_bytes())
    from brachiation_mj.mjcf import loader

    for name in (loader.SCENE_FILE, loader.ROBOT_FILE):
        h.update((loader.asset_dir() / name).read_bytes())
    return h.hexdigest()[:16]


def describe(T, options: SwingOptions) -> dict[str, Any]:
    """The description a key hashes (JSON-ready): the T rule and ``options``."""
    from brachiation_mj.planning.gaps import swing_gap

    gap = swing_gap(options.hand, options.spacing, options.height, options.robot, options.tilt)
    if isinstance(T, str):
        if T.strip().lower() != "auto":
            raise ParameterError(f"T must be a number of seconds or 'auto', got {T!r}")
        rule: Any = "auto"
    else:
        # any T > 0, as solve takes (ParameterError naming it otherwise), to 1e-12 s: a T one
        # rounding away from another is the same plan
        rule = round(check_swing_time(T), 12)
    return {
        "format": FORMAT_VERSION,
        "code": code_version(),
        "robot": options.robot.to_dict(),
        "motor": options.motor.to_dict(),
        "gap": gap.to_dict(),
        "T": rule,
        "options": keyed_options(options),
    }


def keyed_options(options: SwingOptions) -> dict[str, Any]:
    """The options of ``options`` a key holds (JSON-ready, ``T_range`` a list): all but
    :data:`UNKEYED_OPTIONS`."""
    return {
        f.name: (list(getattr(options, f.name)) if f.name == "T_range" else getattr(options, f.name))
        for f in sorted(dataclasses.fields(options), key=lambda f: f.name)
        if f.name not in UNKEYED_OPTIONS
    }


def key_for(T: float | str = SWING_TIME, options: SwingOptions | None = None, **overrides: Any) -> str:
    """The key :func:`plan` would file these arguments under (nothing planned)."""
    return plan_key(describe(T, swing_options(options, overrides)))


def plan_key(description: dict[str, Any]) -> str:
    """The SHA-256 (hex, 32) of a description (:func:`describe`)."""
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
        """Whether the swing is motor-feasible (its figures' ``feasible``)."""
        return bool(self.figures["feasible"])

    @property
    def T(self) -> float:
        """The swing's duration (s)."""
        return float(self.figures["T"])

    @property
    def effort_n2m2s(self) -> float:
        """The swing's effort, the integral of the squared torques (N^2 m^2 s)."""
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
        (tmp / "result.json").write_text(
            json.dumps({"description": description, "figures": figures}, default=float, indent=1)
        )
    return path


def _cached(
    description: dict[str, Any], cache: bool, t0: float, solve: Callable[[], tuple[Trajectory, dict[str, Any]]]
) -> Plan:
    """The plan filed under ``description``'s key: read from the disk cache where it is there
    (and ``cache``), else ``solve()``'d (the trajectory and its figures) and stored unless
    ``cache`` is False; its planning time counted from ``t0``."""
    key = plan_key(description)
    path = cache_root() / key
    if cache:
        hit = _load(path, description)
        if hit is not None:
            return Plan(hit[0], hit[1], True, time.perf_counter() - t0, key, path)
    trajectory, figures = solve()
    stored_path = _store(path, trajectory, description, figures) if cache else None
    return Plan(trajectory, figures, False, time.perf_counter() - t0, key, stored_path)


def plan(
    T: float | str = SWING_TIME,
    options: SwingOptions | None = None,
    *,
    cache: bool = True,
    progress: Progress | None = None,
    **overrides: Any,
) -> Plan:
    """:func:`~brachiation_mj.planning.collocation.solve` (same arguments: ``options`` a
    :class:`SwingOptions`, ``overrides`` its field names) behind the disk cache.
    ``cache=False`` plans and stores nothing. ``progress`` as ``solve``'s (a hit reports none)."""
    t0 = time.perf_counter()
    opts = swing_options(options, overrides)

    def solve() -> tuple[Trajectory, dict[str, Any]]:
        from brachiation_mj.planning import collocation  # the solver, imported only on a miss

        res = collocation.solve(T, options=opts, progress=progress)
        return res.trajectory, res.to_dict()

    return _cached(describe(T, opts), cache, t0, solve)


def plan_near(
    start: Trajectory, start_key: str, options: SwingOptions | None = None, *, cache: bool = True, **overrides: Any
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
    ``options`` and ``overrides`` as there; ``seed`` and ``guesses`` are not used). ``figures["method"]``:
    ``near``, ``continuation``, ``anchor``, ``anchor (T off the DT grid)`` or ``anchor (infeasible)``."""
    t0 = time.perf_counter()
    opts = swing_options(options, overrides)
    description = describe("auto", opts)
    description["start"] = str(start_key)
    description["routes"] = list(NEAR_ROUTES)
    return _cached(description, cache, t0, lambda: _solve_near(start, opts, t0))


def _solve_near(start: Trajectory, opts: SwingOptions, t0: float) -> tuple[Trajectory, dict[str, Any]]:
    """:func:`plan_near`'s routes, in order (its docstring); the figures add the route and the
    wall time since ``t0``."""
    from brachiation_mj.planning import collocation  # the solver, imported only on a miss

    res = collocation.solve_near(start, options=opts)
    method = "near"
    if res is None:  # the same branch followed in small steps of the gap's geometry
        res = collocation.solve_by_continuation(start, options=opts)
        method = "continuation"
    if res is None:  # the gap's own least-effort swing, from a cold start (as solve("auto") starts)
        anchor = collocation.least_effort_swing(opts.T_range, options=opts)
        method = "anchor"
        res = collocation.solve_near(anchor.trajectory, options=opts) if anchor.feasible else None
        if res is None:  # the anchor itself: feasible at its own T (off the DT grid), or how far
            res = anchor
            method = "anchor (T off the DT grid)" if anchor.feasible else "anchor (infeasible)"
    return res.trajectory, {**res.to_dict(), "method": method, "wall_time_s": time.perf_counter() - t0}


__all__ = [
    "FORMAT_VERSION",
    "NEAR_ROUTES",
    "PLANNER_MODULES",
    "UNKEYED_OPTIONS",
    "Plan",
    "cache_root",
    "code_version",
    "describe",
    "key_for",
    "keyed_options",
    "plan",
    "plan_key",
    "plan_near",
]
