"""The atlas's grid, its Zarr store (resume, refusal of another grid, overwrite), and work units."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("zarr", reason="zarr is the optional [sweep] extra")
pytest.importorskip("xarray", reason="xarray is the optional [sweep] extra")

from brachiation_mj.errors import ParameterError  # noqa: E402
from brachiation_mj.studies.atlas_store import (  # noqa: E402
    AtlasStore,
    AtlasStoreError,
    Grid,
    open_dataset,
    parse_range,
    plan_units,
)


def test_parse_range_inclusive_lists_and_errors():
    T = parse_range("T", "0.50:0.90:0.005")
    assert len(T) == 81 and T[0] == 0.5 and T[-1] == 0.9 and T[40] == 0.7
    assert parse_range("spacing", "0.20:0.30:0.005")[-1] == 0.3
    assert parse_range("hand", "1,2") == (1.0, 2.0)
    assert parse_range("gear", 33.1) == (33.1,)
    with pytest.raises(ParameterError, match=r"--T '0.5:0.9:0.03': the step 0.03 does not divide"):
        parse_range("T", "0.5:0.9:0.03")
    with pytest.raises(ParameterError, match=r"reversed \(stop 0.5 < start 0.9\)"):
        parse_range("T", "0.9:0.5:0.01")
    with pytest.raises(ParameterError, match=r"the step must be > 0, got -0.01"):
        parse_range("T", "0.5:0.9:-0.01")
    with pytest.raises(ParameterError, match=r"strictly increasing"):
        parse_range("T", "0.6,0.5")
    with pytest.raises(ParameterError, match=r"is not a number"):
        parse_range("T", "fast")
    with pytest.raises(ParameterError, match=r"--T is empty"):
        parse_range("T", " ")
    with pytest.raises(ParameterError, match=r"T must be a finite number, got nan"):
        parse_range("T", "nan:1:0.1")


def _grid(**kw):
    base = dict(hand=(1, 2), T=(0.6, 0.62, 0.64), spacing=(0.24, 0.25), gear=(33.1,), options={"margin": 0.0})
    base.update(kw)
    return Grid(**base)


def test_grid_validation_names_the_value():
    with pytest.raises(ParameterError, match="payload must be >= 0, got -0.1"):
        _grid(payload=(-0.1,))
    with pytest.raises(ParameterError, match="gear must be > 0, got 0.0"):
        _grid(gear=(0.0,))
    with pytest.raises(ParameterError, match="hand must be 1 or 2, got 3"):
        _grid(hand=(3,))
    # a line runs along T in the grid's order and stores each answer at its index: an unsorted
    # or repeated axis would file answers under another T (or never finish the line)
    with pytest.raises(
        ParameterError,
        match=r"the T axis must be strictly increasing \(sorted, no repeats\), "
        r"got \(0.65, 0.64\)",
    ):
        _grid(T=(0.65, 0.64))
    with pytest.raises(ParameterError, match=r"the T axis must be strictly increasing .*got \(0.645, 0.645\)"):
        _grid(T=(0.645, 0.645))
    with pytest.raises(ParameterError, match=r"the hand axis must be strictly increasing"):
        _grid(hand=(2, 1))
    with pytest.raises(ParameterError, match="height must be a finite number, got nan"):
        _grid(height=(float("nan"),))
    with pytest.raises(ParameterError, match="the hand axis is empty"):
        _grid(hand=())
    with pytest.raises(ParameterError, match=r"the spacing axis must be a tuple of values, got \[0.25\]"):
        _grid(spacing=[0.25])
    from brachiation_mj.studies import atlas

    with pytest.raises(ParameterError, match=r"the T axis must be a sequence of values \(e.g. \(0.6,\)\), got 0.6"):
        atlas.make_grid(T=0.6, spacing=(0.25,))
    with pytest.raises(ParameterError, match=r"the hand axis must be a sequence of values .*got 2"):
        atlas.make_grid(hand=2, T=(0.6,), spacing=(0.25,))
    with pytest.raises(ParameterError, match="hand must be 1 or 2, got 'x'"):
        atlas.make_grid(hand=("x",), T=(0.6,), spacing=(0.25,))
    assert atlas.make_grid(hand=[1.0, 2], T=[0.6], spacing=np.array([0.25])).hand == (1, 2)


def test_units_are_whole_lines_covering_the_grid_once():
    g = _grid()
    units = plan_units(g, workers=2)  # 4 lines: one unit each, whatever the workers
    assert len(units) == 4 and all(u.points == len(g.T) for u in units)
    assert plan_units(g, workers=8) == units
    covered = sorted((u.index, t) for u in units for t in u.t_indices)
    assert len(covered) == g.size == len(set(covered))
    long = plan_units(_grid(spacing=tuple(0.2 + 0.005 * k for k in range(21))), workers=2)
    assert len(long) == 42 and all(u.points == 3 for u in long)  # 42 lines: never split


def test_store_resumes_refuses_another_grid_and_overwrites(tmp_path):
    g = _grid()
    path = tmp_path / "atlas.zarr"
    store = AtlasStore(path, g)
    units = plan_units(g, workers=1)
    assert store.done().shape == g.shape and not store.done().any()
    u = units[0]
    store.write(
        u,
        [
            {
                "feasible": True,
                "effort": 0.01 * (k + 1),
                "envelope_margin_min_nm": 0.2,
                "least_violation_nm": None,
                "status": "Solve_Succeeded",
                "solve_time_s": 0.1,
                "iterations": 12,
            }
            for k in range(u.points)
        ],
    )
    # reopened with the same grid: the finished unit is not planned again
    again = AtlasStore(path, g)
    left = plan_units(g, workers=1, done=again.done())
    assert len(left) == len(units) - 1 and u not in left
    ds = open_dataset(path)
    ih, ix, iz, ig, ip = u.index
    np.testing.assert_allclose(
        ds["effort"].values[ih, list(u.t_indices), ix, iz, ig, ip], [0.01 * (k + 1) for k in range(u.points)]
    )
    assert ds["status_name"].values[ih, u.t_indices[0], ix, iz, ig, ip] == "Solve_Succeeded"
    assert ds["status_name"].values[ih, u.t_indices[0], 1 - ix, iz, ig, ip] == "not computed"
    assert ds["effort"].attrs["units"] == "N^2 m^2 s"
    # another grid: refused, naming the difference, and the store is intact
    other = _grid(T=(0.6, 0.62))
    with pytest.raises(AtlasStoreError, match=r"T: store has \[0.6, 0.62, 0.64\], asked \[0.6, 0.62\]"):
        AtlasStore(path, other)
    assert open_dataset(path)["done"].values.sum() == u.points
    with pytest.raises(AtlasStoreError, match=r"option margin: store has 0.0, asked 0.1"):
        AtlasStore(path, _grid(options={"margin": 0.1}))
    fresh = AtlasStore(path, other, overwrite=True)
    assert fresh.done().shape == other.shape and not fresh.done().any()


def test_store_opens_with_plain_xarray_without_warnings(tmp_path):
    import warnings

    import xarray as xr

    g = _grid()
    path = tmp_path / "atlas.zarr"
    store = AtlasStore(path, g)
    u = plan_units(g, workers=1)[0]
    store.write(
        u,
        [
            {
                "feasible": False,
                "effort": None,
                "envelope_margin_min_nm": -0.5,
                "least_violation_nm": 0.25 + k,
                "status": "Solve_Succeeded",
                "solve_time_s": 0.1,
                "iterations": 30,
            }
            for k in range(u.points)
        ],
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # consolidated metadata: no fallback warning
        ds = xr.open_zarr(str(path))
        ih, ix, iz, ig, ip = u.index
        np.testing.assert_array_equal(
            ds["least_violation_nm"].values[ih, list(u.t_indices), ix, iz, ig, ip], [0.25 + k for k in range(u.points)]
        )
        assert int(ds["done"].sum()) == u.points


def test_a_path_that_is_not_an_atlas_is_refused_and_kept(tmp_path):
    path = tmp_path / "results"
    path.mkdir()
    (path / "mine.txt").write_text("keep me")
    with pytest.raises(AtlasStoreError, match="exists and is not an atlas store"):
        AtlasStore(path, _grid())
    assert (path / "mine.txt").read_text() == "keep me"
    with pytest.raises(AtlasStoreError, match="is not a Zarr store|not an atlas"):
        open_dataset(path)
