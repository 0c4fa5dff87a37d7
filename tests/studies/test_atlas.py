"""The atlas sweep on a real LocalCluster: resumption after an interruption, refusal of another
grid, the CLI. The solver here is a stand-in with a known answer (the collocation solves are
tested in test_gaps.py and, against find, in test_atlas_find.py)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

pytest.importorskip("distributed", reason="dask.distributed is the optional [sweep] extra")

from brachiation_mj.cli.main import main  # noqa: E402
from brachiation_mj.studies import atlas  # noqa: E402
from brachiation_mj.studies.atlas_store import AtlasStoreError, open_dataset  # noqa: E402


def _centre(hand, spacing):
    """The stand-in's feasible centre T*(X) = 0.62 + 0.5 (X - 0.25) (+0.02 for hand 2), s."""
    return 0.62 + 0.5 * (spacing - 0.25) + (0.02 if hand == 2 else 0.0)


def fake_solver(unit):
    """Feasible where |T - T*(X)| <= 0.03 (:func:`_centre`)."""
    out = []
    for T in unit.T:
        centre = _centre(unit.hand, unit.spacing)
        ok = abs(T - centre) <= 0.03 + 1e-9
        out.append(
            {
                "feasible": ok,
                "effort": 0.01 + (T - centre) ** 2 + (unit.spacing - 0.25) ** 2 if ok else None,
                "envelope_margin_min_nm": 0.3 - 10 * abs(T - centre),
                "least_violation_nm": None if ok else 10 * abs(T - centre) - 0.3,
                "status": "Solve_Succeeded",
                "solve_time_s": 0.01,
                "iterations": 7,
            }
        )
    return out


def failing_solver(unit):
    if unit.hand == 2 and unit.spacing > 0.245:
        raise RuntimeError("worker lost")
    return fake_solver(unit)


def _assert_every_point_holds_the_stand_in_answer(out, grid):
    ds = open_dataset(out)
    assert ds["done"].values.all()
    for ih, hand in enumerate(grid.hand):
        for ix, X in enumerate(grid.spacing):
            for it, T in enumerate(grid.T):
                assert bool(ds["feasible"].values[ih, it, ix, 0, 0, 0]) == (abs(T - _centre(hand, X)) <= 0.03 + 1e-9)


def _grid():
    return atlas.make_grid(hand=(1, 2), T=tuple(np.round(np.arange(0.55, 0.7001, 0.01), 3)), spacing=(0.23, 0.24, 0.25))


def test_sweep_resumes_after_an_interruption_and_computes_only_what_is_missing(tmp_path):
    grid, out = _grid(), tmp_path / "atlas.zarr"
    with pytest.raises(RuntimeError, match="worker lost"):
        atlas.run_sweep(grid, out, workers=2, solver=failing_solver)
    kept = open_dataset(out)["done"].values
    assert 0 < kept.sum() < grid.size  # what finished before the failure is stored
    seen = []
    res = atlas.run_sweep(grid, out, workers=2, solver=fake_solver, progress=lambda d, t, w: seen.append((d, t)))
    assert res.points_total == grid.size and res.points_computed == grid.size - kept.sum()
    assert seen[0] == (kept.sum(), grid.size) and seen[-1] == (grid.size, grid.size)
    _assert_every_point_holds_the_stand_in_answer(out, grid)
    again = atlas.run_sweep(grid, out, workers=1, solver=fake_solver)
    assert again.points_computed == 0 and again.units_computed == 0


def fake_start(unit):
    """A stand-in anchor: the stand-in's feasible centre of the line (s)."""
    return _centre(unit.hand, unit.spacing)


def fake_run(unit, centre, part):
    """The stand-in's points of one run from the centre: T >= centre ("up") or below ("down"),
    as T indices and points in increasing T."""
    points = dict(zip(unit.t_indices, fake_solver(unit)))
    idx = tuple(i for i, T in zip(unit.t_indices, unit.T) if (T >= centre - 1e-12) == (part == "up"))
    return idx, [points[i] for i in idx]


def failing_run(unit, centre, part):
    if part == "down" and unit.hand == 2 and unit.spacing > 0.245:
        raise RuntimeError("worker lost")
    return fake_run(unit, centre, part)


def test_staged_sweep_stores_each_run_and_resumes_whole_lines(tmp_path):
    """The sweep's default two-stage path (a line's anchor, then its up and down runs as two
    tasks): a run that fails leaves its line's other run stored; the second run recomputes that
    line whole and every point holds the stand-in's answer."""
    grid, out = _grid(), tmp_path / "atlas.zarr"
    with pytest.raises(RuntimeError, match="worker lost"):
        atlas.run_sweep(grid, out, workers=2, stages=(fake_start, failing_run))
    done = open_dataset(out)["done"].values[:, :, :, 0, 0, 0]  # (hand, T, spacing)
    assert 0 < done.sum() and not done[1, :, 2].all()  # finished runs are kept; the failing line is not whole
    whole = int(done.all(axis=1).sum())
    res = atlas.run_sweep(grid, out, workers=2, stages=(fake_start, fake_run))
    assert res.points_computed == grid.size - whole * len(grid.T) and res.units_computed == 6 - whole
    _assert_every_point_holds_the_stand_in_answer(out, grid)


def test_another_grid_is_refused_and_the_store_kept(tmp_path):
    out = tmp_path / "atlas.zarr"
    atlas.run_sweep(_grid(), out, workers=1, solver=fake_solver)
    other = atlas.make_grid(hand=(2,), T=(0.6, 0.61), spacing=(0.25,))
    with pytest.raises(AtlasStoreError, match=r"hand: store has \[1, 2\], asked \[2\]"):
        atlas.run_sweep(other, out, workers=1, solver=fake_solver)
    assert open_dataset(out)["done"].values.all()


def test_overwrite_replaces_only_an_atlas(tmp_path, capsys):
    """--overwrite replaces an atlas of another grid, never a folder or file that is not an
    atlas; a store inside a file is refused naming the file. Nothing is computed or lost."""
    mine = tmp_path / "results"
    mine.mkdir()
    (mine / "data.txt").write_text("keep me")
    plain = tmp_path / "notes.txt"
    plain.write_text("keep me too")
    argv = ["sweep", "--hand", "2", "--T", "0.64", "--spacing", "0.25", "--workers", "1", "--json"]
    assert main([*argv, "--out", str(mine), "--overwrite"]) == 2
    assert "is not an atlas store (--overwrite replaces only an atlas)" in capsys.readouterr().err
    assert main([*argv, "--out", str(plain), "--overwrite"]) == 2
    assert "is not an atlas store" in capsys.readouterr().err
    assert main([*argv, "--out", str(plain / "a.zarr")]) == 2
    assert "cannot be written: " in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt", "results"]
    assert (mine / "data.txt").read_text() == "keep me" and plain.read_text() == "keep me too"
    assert [p.name for p in mine.iterdir()] == ["data.txt"]


def test_cli_sweep_and_atlas_pictures(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(atlas, "solve_unit", fake_solver)
    monkeypatch.setattr(atlas.run_sweep, "__kwdefaults__", {**atlas.run_sweep.__kwdefaults__, "solver": fake_solver})
    out = tmp_path / "a.zarr"
    rc = main(
        [
            "sweep",
            "--hand",
            "1,2",
            "--T",
            "0.55:0.70:0.01",
            "--spacing",
            "0.23,0.24,0.25",
            "--workers",
            "1",
            "--out",
            str(out),
            "--json",
        ]
    )
    cap = capsys.readouterr()
    assert rc == 0 and cap.err == ""
    d = json.loads(cap.out)
    assert d["points_total"] == 2 * 16 * 3 and d["points_computed"] == 96 and d["engine"]["workers"] == 1
    rc = main(["atlas", str(out), "--out", str(tmp_path / "fig"), "--json"])
    s = json.loads(capsys.readouterr().out)
    assert rc == 0 and sorted(p.rsplit("/", 1)[1] for p in s["figures"]) == ["atlas_hand1.png", "atlas_hand2.png"]
    assert s["hands"]["1"]["window_at_paper_spacing_s"] == [pytest.approx(0.59), pytest.approx(0.65)]
    assert math.isclose(s["hands"]["2"]["least_effort_T_s"], 0.64)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--T", "0.9:0.5:0.01"], "reversed"),
        (["--T", "0.5:0.9:0.03"], "does not divide"),
        (["--payload", "-0.1"], "payload must be >= 0"),
        (["--gear", "0"], "gear must be > 0"),
        (["--hand", "3"], "hand must be 1 or 2"),
        (["--dock-time", "1"], "dock_time_s must be <= 0.35, got 1.0"),
    ],
)
def test_cli_bad_input_names_the_value(tmp_path, capsys, argv, message):
    rc = main(["sweep", "--out", str(tmp_path / "x.zarr"), "--workers", "1", *argv, "--json"])
    assert rc == 2 and message in capsys.readouterr().err
    assert not (tmp_path / "x.zarr").exists()


def test_unreachable_scheduler_from_the_cli(tmp_path, capsys):
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    rc = main(
        [
            "sweep",
            "--T",
            "0.6",
            "--spacing",
            "0.25",
            "--out",
            str(tmp_path / "y.zarr"),
            "--scheduler",
            f"tcp://127.0.0.1:{port}",
            "--json",
        ]
    )
    assert rc == 2 and f"cannot reach the dask scheduler at tcp://127.0.0.1:{port}" in capsys.readouterr().err
    assert not (tmp_path / "y.zarr").exists()
