"""The feasibility atlas on disk: its grid, its Zarr store, and how the grid splits into work.

A grid has one axis per swept quantity (hand, T, spacing, height, gear, payload) and fixed
options (docking time, envelope margin, collocation knots). Its results live in a Zarr store
(one array per result, one dimension per axis, readable as an ``xarray.Dataset`` by
:func:`open_dataset`), written work unit by work unit as they finish; a ``done`` array marks
the points stored, so a second run computes only what is missing and an interrupted run loses
no finished point. A store remembers its grid: opening it with another grid says how they
differ and refuses unless told to overwrite.

Work units (:func:`plan_units`) are whole lines of the grid: all T values at one point of the
other axes (hand, spacing, height, gear, payload), solved by
:func:`brachiation_mj.planning.collocation.solve_line`: from the problem's branch, outward in
T from its least-effort swing, each point from its neighbour, then a second pass at the
feasible region's edges. A line's points share that one start, so a point's value does not
depend on how the grid was cut into units or how many workers there are. The sweep runs a
line as three tasks (:func:`.atlas.run_sweep`): its start, then its two runs from it (up and
down in T) side by side; each run is stored as it finishes, and a line with any point missing
is recomputed whole.
"""

from __future__ import annotations

import itertools
import json
import math
import shutil
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from brachiation_mj.checks import check_int, check_nonnegative, check_number
from brachiation_mj.errors import BrachiationError, ParameterError

if TYPE_CHECKING:
    import zarr


class AtlasStoreError(BrachiationError, ValueError):
    """A store that is not an atlas, or one written for another grid."""


#: Swept axes in storage order, with their units (for the store's metadata).
AXES: tuple[str, ...] = ("hand", "T", "spacing", "height", "gear", "payload")
AXIS_UNITS: dict[str, str] = {"hand": "", "T": "s", "spacing": "m", "height": "m", "gear": "", "payload": "kg"}

#: Result variables per point: name -> (numpy dtype, fill value, unit).
VARIABLES: dict[str, tuple[str, Any, str]] = {
    "done": ("bool", False, ""),
    "feasible": ("bool", False, ""),
    "effort": ("float64", math.nan, "N^2 m^2 s"),
    "envelope_margin_min_nm": ("float64", math.nan, "N m"),
    "least_violation_nm": ("float64", math.nan, "N m"),
    "status": ("int16", -1, ""),
    "solve_time_s": ("float64", math.nan, "s"),
    "iterations": ("int32", -1, ""),
}

#: Solver statuses stored as small integers (the code list is kept in the store's attributes).
STATUS_CODES: tuple[str, ...] = (
    "Solve_Succeeded",
    "Solved_To_Acceptable_Level",
    "Infeasible_Problem_Detected",
    "Maximum_Iterations_Exceeded",
    "Restoration_Failed",
    "Error_In_Step_Computation",
    "Search_Direction_Becomes_Too_Small",
    "Not_Enough_Degrees_Of_Freedom",
    "Invalid_Number_Detected",
    "Maximum_CpuTime_Exceeded",
    "unreachable_posture",
    "warm_failed",
    "other",
)

FORMAT_VERSION = 1


def status_code(status: str) -> int:
    """The stored code of an IPOPT (or our own) status string; unknown ones are ``other``
    (``warm_failed: <IPOPT status>`` of :func:`~brachiation_mj.planning.collocation.solve_line` is ``warm_failed``)."""
    if status.startswith("warm_failed"):
        status = "warm_failed"
    try:
        return STATUS_CODES.index(status)
    except ValueError:
        return STATUS_CODES.index("other")


def _decimals(x: float) -> int:
    s = f"{x:.12g}"
    return len(s.split(".")[1]) if "." in s and "e" not in s else 12


def parse_range(name: str, text: str | float | Sequence[float]) -> tuple[float, ...]:
    """An axis from ``start:stop:step`` (inclusive; the step must divide the range), a comma
    list ``a,b,c`` (strictly increasing), one number, or a sequence of numbers."""
    if isinstance(text, bool):
        raise ParameterError(f"--{name} must be numbers, got {text!r}")
    if isinstance(text, (int, float)):
        return (check_number(name, text),)
    if not isinstance(text, str):
        values = tuple(check_number(f"{name}[{i}]", v) for i, v in enumerate(text))
        return _increasing(name, values, str(list(text)))
    s = text.strip()
    if not s:
        raise ParameterError(f"--{name} is empty")
    try:
        if ":" in s:
            parts = s.split(":")
            if len(parts) != 3:
                raise ParameterError(f"--{name} {text!r}: a range is start:stop:step")
            start, stop, step = (float(p) for p in parts)
            for v in (start, stop, step):
                check_number(name, v)
            if step <= 0:
                raise ParameterError(f"--{name} {text!r}: the step must be > 0, got {step:g}")
            if stop < start:
                raise ParameterError(f"--{name} {text!r}: the range is reversed (stop {stop:g} < start {start:g})")
            n = (stop - start) / step
            if abs(n - round(n)) > 1e-6:
                raise ParameterError(
                    f"--{name} {text!r}: the step {step:g} does not divide the range "
                    f"{start:g}..{stop:g} ({n:.4f} steps)"
                )
            nd = max(_decimals(start), _decimals(step))
            return tuple(round(start + k * step, nd) for k in range(int(round(n)) + 1))
        values = tuple(float(p) for p in s.split(","))
    except ValueError as exc:
        if isinstance(exc, ParameterError):
            raise
        raise ParameterError(f"--{name} {text!r} is not a number, a list a,b,c or a range start:stop:step") from exc
    for v in values:
        check_number(name, v)
    return _increasing(name, values, text)


def _increasing(name: str, values: tuple[float, ...], text: str) -> tuple[float, ...]:
    if not values:
        raise ParameterError(f"--{name} {text!r} is empty")
    if any(b <= a for a, b in zip(values, values[1:])):
        raise ParameterError(f"--{name} {text!r}: values must be strictly increasing")
    return values


@dataclass(frozen=True)
class Grid:
    """The points of an atlas: one tuple of values per axis, and the options fixed for all."""

    hand: tuple[int, ...] = (1, 2)
    T: tuple[float, ...] = ()
    spacing: tuple[float, ...] = ()
    height: tuple[float, ...] = (0.0,)
    gear: tuple[float, ...] = ()
    payload: tuple[float, ...] = (0.0,)
    options: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in AXES:
            values = getattr(self, name)
            if not isinstance(values, tuple):
                raise ParameterError(f"the {name} axis must be a tuple of values, got {values!r}")
            if len(values) == 0:
                raise ParameterError(f"the {name} axis is empty")
        for h in self.hand:
            if h not in (1, 2):
                raise ParameterError(f"hand must be 1 or 2, got {h!r}")
        for t in self.T:
            check_number("T", t, low=0.0, low_open=True)
        for x in self.spacing:
            check_number("spacing", x, low=0.0, low_open=True)
        for z in self.height:
            check_number("height", z)
        for g in self.gear:
            check_number("gear", g, low=0.0, low_open=True)
        for p in self.payload:
            check_nonnegative("payload", p)
        if len(set(self.hand)) != len(self.hand):
            raise ParameterError(f"hand values repeat: {self.hand!r}")
        # each axis strictly increasing: a line's continuation runs along T in the grid's
        # order and stores each result at its index, and a store is read by its coordinates
        for name in AXES:
            values = getattr(self, name)
            if any(not b > a for a, b in zip(values, values[1:])):
                raise ParameterError(
                    f"the {name} axis must be strictly increasing (sorted, no repeats), got {values!r}"
                )

    @property
    def shape(self) -> tuple[int, ...]:
        """The number of values of each axis, in the order of ``AXES``."""
        return tuple(len(getattr(self, a)) for a in AXES)

    @property
    def size(self) -> int:
        """The number of points of the grid."""
        return int(np.prod(self.shape))

    def axis(self, name: str) -> tuple:
        """The values of the axis ``name`` (one of ``AXES``)."""
        return getattr(self, name)

    def to_dict(self) -> dict[str, Any]:
        """The grid as JSON-ready lists per axis and its options (sorted)."""
        d: dict[str, Any] = {a: list(getattr(self, a)) for a in AXES}
        d["options"] = dict(sorted(self.options.items()))
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Grid:
        """The grid of ``d`` (as :meth:`to_dict` writes it)."""
        return cls(
            hand=tuple(int(h) for h in d["hand"]),
            **{a: tuple(float(v) for v in d[a]) for a in AXES[1:]},
            options=dict(d.get("options", {})),
        )

    def differences(self, other: Grid) -> list[str]:
        """How ``other`` differs from this grid, one line per axis or option."""
        out = []
        for a in AXES:
            mine, theirs = getattr(self, a), getattr(other, a)
            if tuple(mine) != tuple(theirs):
                out.append(f"{a}: store has {_describe(mine)}, asked {_describe(theirs)}")
        keys = sorted(set(self.options) | set(other.options))
        for k in keys:
            if self.options.get(k) != other.options.get(k):
                out.append(f"option {k}: store has {self.options.get(k)!r}, asked {other.options.get(k)!r}")
        return out


def _describe(values: Sequence[float]) -> str:
    if len(values) <= 4:
        return "[" + ", ".join(f"{v:g}" for v in values) + "]"
    return f"{len(values)} values {values[0]:g}..{values[-1]:g}"


@dataclass(frozen=True)
class WorkUnit:
    """One line of the grid (fixed hand, spacing, height, gear, payload) over a run of T indices."""

    index: tuple[int, int, int, int, int]  # indices of (hand, spacing, height, gear, payload)
    t_indices: tuple[int, ...]
    hand: int
    spacing: float
    height: float
    gear: float
    payload: float
    T: tuple[float, ...]
    options: tuple[tuple[str, Any], ...]

    @property
    def points(self) -> int:
        """The number of grid points of the unit (its T indices)."""
        return len(self.t_indices)


def plan_units(grid: Grid, workers: int, done: np.ndarray | None = None) -> list[WorkUnit]:
    """The grid's work units, one per line (see the module docstring), leaving out units whose
    points are all done. ``workers`` is checked (>= 1) but does not cut lines.

    ``done`` is the store's ``done`` array (grid shape); a unit with any point missing is
    recomputed whole, since its points share one continuation.
    """
    workers = check_int("workers", workers, low=1)
    nT = len(grid.T)
    lines = list(
        itertools.product(
            *(
                range(n)
                for n in (len(grid.hand), len(grid.spacing), len(grid.height), len(grid.gear), len(grid.payload))
            )
        )
    )
    length = nT  # a whole line per unit (module docstring)
    units = []
    opts = tuple(sorted(grid.options.items()))
    for ih, ix, iz, ig, ip in lines:
        for start in range(0, nT, length):
            ts = tuple(range(start, min(nT, start + length)))
            if done is not None and bool(np.all(done[ih, list(ts), ix, iz, ig, ip])):
                continue
            units.append(
                WorkUnit(
                    index=(ih, ix, iz, ig, ip),
                    t_indices=ts,
                    hand=grid.hand[ih],
                    spacing=grid.spacing[ix],
                    height=grid.height[iz],
                    gear=grid.gear[ig],
                    payload=grid.payload[ip],
                    T=tuple(grid.T[i] for i in ts),
                    options=opts,
                )
            )
    return units


class AtlasStore:
    """An atlas's Zarr store: create or reopen it for a grid, write units, read it back."""

    def __init__(self, path: str | Path, grid: Grid, *, overwrite: bool = False) -> None:
        import zarr

        self.path = Path(path)
        self.grid = grid
        if self.check(self.path, grid, overwrite=overwrite):
            self._group = zarr.open_group(str(self.path), mode="r+")
            return
        self._create(overwrite=overwrite)

    @classmethod
    def check(cls, path: str | Path, grid: Grid, *, overwrite: bool = False) -> bool:
        """Whether ``path`` already holds an atlas of ``grid`` (True: it will be resumed; False:
        it will be created). Raises AtlasStoreError, touching nothing, where it holds something
        other than an atlas (``overwrite`` or not: it replaces only an atlas of another grid),
        or an atlas of another grid and ``overwrite`` is not given; OutputPathError where no
        store can be made at ``path`` (:func:`~brachiation_mj.atomic.check_output`)."""
        from brachiation_mj.atomic import check_output

        path = Path(path)
        if not path.exists():
            check_output(path, kind="files_in", name="atlas store")
            return False
        stored = cls._stored_grid_at(path)
        if stored is not None and not stored.differences(grid):
            return True
        if stored is None:
            raise AtlasStoreError(
                f"{path} exists and is not an atlas store (--overwrite replaces only an atlas); choose another --out"
            )
        check_output(path, kind="files_in", name="atlas store")
        if not overwrite:
            diff = "; ".join(stored.differences(grid))
            raise AtlasStoreError(
                f"{path} holds an atlas of another grid ({diff}); "
                "pass --overwrite to replace it, or choose another --out"
            )
        return False

    @staticmethod
    def _stored_grid_at(path: Path) -> Grid | None:
        import zarr

        try:
            g = zarr.open_group(str(path), mode="r")
            attrs = dict(g.attrs)
        except Exception:
            return None
        if attrs.get("brachiation_mj_atlas") != FORMAT_VERSION or "grid" not in attrs:
            return None
        grid = attrs["grid"]
        if not isinstance(grid, dict):
            return None
        try:
            return Grid.from_dict(grid)
        except (KeyError, TypeError, ValueError):
            return None

    def _create(self, *, overwrite: bool) -> None:
        """Build the empty store beside its final name, then move it in (an old store is only
        removed once the new one is complete)."""
        import zarr

        tmp = self.path.with_name(f".{self.path.name}.tmp")
        if tmp.exists():
            shutil.rmtree(tmp)
        g = zarr.open_group(str(tmp), mode="w")
        shape, chunks = self.grid.shape, (1, len(self.grid.T), 1, 1, 1, 1)
        for a in AXES:
            values = np.asarray(getattr(self.grid, a), dtype="int64" if a == "hand" else "float64")
            arr = g.create_array(a, shape=values.shape, dtype=values.dtype, dimension_names=(a,))
            arr[:] = values
            arr.attrs["units"] = AXIS_UNITS[a]
        for name, (dtype, fill, unit) in VARIABLES.items():
            arr = g.create_array(name, shape=shape, chunks=chunks, dtype=dtype, fill_value=fill, dimension_names=AXES)
            arr.attrs["units"] = unit
        g.attrs.update(
            {"brachiation_mj_atlas": FORMAT_VERSION, "grid": self.grid.to_dict(), "status_codes": list(STATUS_CODES)}
        )
        # consolidated metadata: a plain ``xarray.open_zarr(path)`` then opens the store without
        # a RuntimeWarning. Written once, here: later writes change chunks, never metadata.
        # (zarr-python warns that Zarr format 3 does not yet specify consolidation; xarray and
        # zarr-python read it, and other readers ignore it.)
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Consolidated metadata is currently not part")
            zarr.consolidate_metadata(str(tmp))
        if self.path.exists():
            if not overwrite:  # pragma: no cover - guarded by __init__
                raise AtlasStoreError(f"{self.path} exists")
            old = self.path.with_name(f".{self.path.name}.old")
            if old.exists():
                shutil.rmtree(old)
            self.path.rename(old)
            tmp.rename(self.path)
            shutil.rmtree(old)
        else:
            tmp.rename(self.path)
        self._group = zarr.open_group(str(self.path), mode="r+")

    def _array(self, name: str) -> zarr.Array:
        """The store's array ``name`` (every variable of :data:`VARIABLES` is an array of the group)."""
        return cast("zarr.Array", self._group[name])

    def done(self) -> np.ndarray:
        """The grid-shaped mask of points already stored."""
        return np.asarray(self._array("done")[...], dtype=bool)

    def write(self, unit: WorkUnit, results: Sequence[dict[str, Any]]) -> None:
        """Store one unit's results (one dict per T, in order); ``done`` is written last."""
        if len(results) != unit.points:
            raise AtlasStoreError(f"unit {unit.index} has {unit.points} points, got {len(results)} results")
        ih, ix, iz, ig, ip = unit.index
        sel = (ih, slice(unit.t_indices[0], unit.t_indices[-1] + 1), ix, iz, ig, ip)
        for name, (dtype, fill, _unit) in VARIABLES.items():
            if name == "done":
                continue
            vals = []
            for r in results:
                v = r.get(name)
                if name == "status":
                    v = status_code(v) if isinstance(v, str) else (fill if v is None else v)
                vals.append(fill if v is None else v)
            self._array(name)[sel] = np.asarray(vals, dtype=dtype)
        self._array("done")[sel] = np.ones(unit.points, dtype=bool)


def open_dataset(path: str | Path):
    """The atlas at ``path`` as an ``xarray.Dataset`` (status decoded to strings in ``status_name``)."""
    import xarray as xr

    path = Path(path)
    if not path.exists():
        raise AtlasStoreError(f"no atlas at {path}")
    try:
        ds = xr.open_zarr(str(path), consolidated=False)
    except Exception as exc:
        raise AtlasStoreError(f"{path} is not a Zarr store: {exc}") from exc
    if ds.attrs.get("brachiation_mj_atlas") != FORMAT_VERSION:
        raise AtlasStoreError(f"{path} is a Zarr store but not an atlas")
    codes = np.array(list(ds.attrs["status_codes"]) + ["not computed"], dtype=object)
    ds = ds.load()
    ds["status_name"] = (AXES, codes[np.where(ds["status"].values < 0, len(codes) - 1, ds["status"].values)])
    return ds


def iter_points(grid: Grid) -> Iterator[dict[str, Any]]:
    """Every point of the grid as a dict of axis values (for small grids and tests)."""
    for values in itertools.product(*(getattr(grid, a) for a in AXES)):
        yield dict(zip(AXES, values))


def grid_json(grid: Grid) -> str:
    """``grid`` as JSON, keys sorted (one text per grid)."""
    return json.dumps(grid.to_dict(), sort_keys=True)
