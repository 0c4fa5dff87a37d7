"""The sweep's points against the same points solved alone (``find``), through a real
LocalCluster and the real collocation solver; and the regular-spacing study."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("distributed", reason="dask.distributed is the optional [sweep] extra")

from brachiation_mj.cli.main import main  # noqa: E402
from brachiation_mj.planning import collocation  # noqa: E402
from brachiation_mj.robot.params import PAPER_ROBOT, bar_spacing  # noqa: E402
from brachiation_mj.studies import atlas  # noqa: E402
from brachiation_mj.studies.atlas_store import open_dataset  # noqa: E402


def test_sweep_points_agree_with_find_alone(tmp_path):
    """Hand 2 at X0, T = 0.644 and 0.648 s (either side of the least-effort 0.6462 s, so the
    line's up and down runs each hold one): the sweep on 2 workers and solve(T) alone agree,
    feasibility identical, effort within 1e-6 relative; and the sweep's three tasks a line give
    what one task of solve_line gives, bit for bit."""
    x0 = round(bar_spacing(PAPER_ROBOT), 5)
    grid = atlas.make_grid(hand=(2,), T=(0.644, 0.648), spacing=(x0,))
    atlas.run_sweep(grid, tmp_path / "a.zarr", workers=2)
    ds = open_dataset(tmp_path / "a.zarr")
    # the line's anchor and its two runs as three tasks give what one task of solve_line gives
    atlas.run_sweep(grid, tmp_path / "one.zarr", workers=2, solver=atlas.solve_unit)
    one = open_dataset(tmp_path / "one.zarr")
    for name in ("feasible", "effort", "envelope_margin_min_nm", "least_violation_nm", "status", "iterations"):
        assert np.array_equal(ds[name].values, one[name].values, equal_nan=True), name
    for i, T in enumerate(grid.T):
        alone = collocation.solve(T, spacing=(x0, x0))
        feasible = bool(ds["feasible"].values[0, i, 0, 0, 0, 0])
        effort = float(ds["effort"].values[0, i, 0, 0, 0, 0])
        assert feasible == alone.feasible is True
        assert abs(effort - alone.effort_n2m2s) <= 1e-6 * alone.effort_n2m2s


def test_spacing_study_and_its_command(capsys):
    """At 0.25 m both hands have a motor-feasible least-effort swing near their X0 optimum
    (hand 2 near 0.646 s, hand 1 near 0.734 s); the command prints the same as JSON."""
    pts = atlas.spacing_study(hand=(1, 2), spacing=(0.25,))
    by_hand = {p.hand: p for p in pts}
    assert by_hand[1].feasible and by_hand[2].feasible
    assert abs(by_hand[2].T_s - 0.646) < 0.01 and abs(by_hand[1].T_s - 0.734) < 0.015
    rows = atlas.spacing_ranges(pts)
    assert rows[0]["ladder_spacing_range_m"] == [0.25, 0.25] and rows[0]["ladder_count"] == 1
    # one hand alone says nothing of a ladder (both hands swing on it), only of itself
    (alone,) = atlas.spacing_ranges([by_hand[2]])
    assert alone["ladder_spacing_range_m"] is None and alone["ladder_count"] is None
    assert alone["hands"] == {2: {"spacing_range_m": [0.25, 0.25], "count": 1}}
    assert main(["spacings", "--spacing", "0.30:0.20:0.01", "--json"]) == 2
    assert "0.3" in capsys.readouterr().err
