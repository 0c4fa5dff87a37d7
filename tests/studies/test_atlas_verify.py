"""``sweep --verify``: a stored atlas re-solved in part, every changed verdict reported."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("zarr", reason="zarr is the optional [sweep] extra")

from brachiation_mj.cli.main import main  # noqa: E402
from brachiation_mj.robot.params import PAPER_ROBOT, bar_spacing  # noqa: E402
from brachiation_mj.studies import atlas  # noqa: E402
from brachiation_mj.studies.atlas_store import AtlasStore, open_dataset, plan_units  # noqa: E402


@pytest.mark.parametrize("value", ["-0.1", "1.5", "nan"])
def test_bad_verify_fraction_is_refused_naming_it(tmp_path, capsys, value):
    rc = main(["sweep", "--out", str(tmp_path / "x.zarr"), "--verify", value, "--json"])
    err = capsys.readouterr().err
    assert rc == 2 and "--verify fraction" in err and value in err
    assert not (tmp_path / "x.zarr").exists()


def test_verify_of_a_missing_store_says_so(tmp_path, capsys):
    assert main(["sweep", "--out", str(tmp_path / "none.zarr"), "--verify", "0.5"]) == 2
    assert "no atlas at" in capsys.readouterr().err


@pytest.mark.slow
def test_verify_reports_no_change_then_the_flipped_verdict(tmp_path, capsys):
    """A tiny atlas (hand 2 at X0, T = 0.62 and 0.64 s, inside the window) solved by its line:
    re-solving all of it changes nothing (exit 0). With one stored verdict flipped, the check
    reports that point and only it (exit 1) and writes nothing; with --update it stores the
    point as re-solved."""
    x0 = round(bar_spacing(PAPER_ROBOT), 5)
    grid = atlas.make_grid(hand=(2,), T=(0.62, 0.64), spacing=(x0,))
    path = tmp_path / "a.zarr"
    store = AtlasStore(path, grid)
    for unit in plan_units(grid, workers=1):
        store.write(unit, atlas.solve_unit(unit))
    assert open_dataset(path)["feasible"].values.all()
    argv = ["sweep", "--out", str(path), "--verify", "1", "--json"]
    assert main(argv) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["points_checked"] == 2 and d["changed"] == 0 and d["guesses"] == 8 and not d["written"]

    import zarr

    zarr.open_group(str(path), mode="r+")["feasible"][0, 1, 0, 0, 0, 0] = False
    before = open_dataset(path)["feasible"].values.copy()
    assert main(argv) == 1
    d = json.loads(capsys.readouterr().out)
    assert d["changed"] == 1 and not d["written"]
    (change,) = d["changes"]
    assert change["point"]["T"] == 0.64 and change["stored_feasible"] is False and change["feasible"] is True
    assert np.array_equal(open_dataset(path)["feasible"].values, before)  # nothing written
    assert main(["sweep", "--out", str(path), "--verify", "1", "--update"]) == 1
    out = capsys.readouterr().out
    assert "1 verdict(s) changed; written into the store" in out and "T 0.64" in out
    assert open_dataset(path)["feasible"].values.all()
