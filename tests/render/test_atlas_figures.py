"""Atlas pictures and summary from a synthetic store (the solver is tested elsewhere)."""

from __future__ import annotations

import matplotlib.image as mpimg
import numpy as np
import pytest

pytest.importorskip("zarr", reason="zarr is the optional [sweep] extra")

from brachiation_mj.render.atlas_figures import draw_atlas, summarize  # noqa: E402
from brachiation_mj.studies.atlas_store import AtlasStore, Grid, open_dataset, plan_units  # noqa: E402


def _synthetic(tmp_path, gears=(33.1,)):
    g = Grid(
        hand=(1, 2), T=tuple(np.round(np.arange(0.56, 0.7001, 0.01), 3)), spacing=(0.23, 0.24, 0.25, 0.26), gear=gears
    )
    store = AtlasStore(tmp_path / "a.zarr", g)
    for u in plan_units(g, workers=1):
        res = []
        for T in u.T:
            centre = 0.62 + (0.02 if u.hand == 2 else 0.0) + 0.5 * (u.spacing - 0.25)
            ok = abs(T - centre) <= 0.03 + 0.01 * (u.gear - 33.1) + 1e-9
            res.append(
                {
                    "feasible": ok,
                    "effort": 0.01 + (T - centre) ** 2 + (u.spacing - 0.25) ** 2 if ok else None,
                    "envelope_margin_min_nm": 0.1 if ok else -0.2,
                    "least_violation_nm": None if ok else 0.2,
                    "status": "Solve_Succeeded",
                    "solve_time_s": 0.1,
                    "iterations": 10,
                }
            )
        store.write(u, res)
    return open_dataset(tmp_path / "a.zarr")


def test_summary_reads_the_window_and_least_effort_point(tmp_path):
    s = summarize(_synthetic(tmp_path))
    assert s["paper_spacing_m"] == 0.25
    h1, h2 = s["hands"][1], s["hands"][2]
    assert h1["least_effort_T_s"] == pytest.approx(0.62) and h1["least_effort_n2m2s"] == pytest.approx(0.01)
    assert h1["window_at_paper_spacing_s"] == (pytest.approx(0.59), pytest.approx(0.65))
    assert h2["window_at_paper_spacing_s"] == (pytest.approx(0.61), pytest.approx(0.67))
    assert h1["feasible_at_paper_point"] is False and h2["points_done"] == 15 * 4


def test_pictures_are_written(tmp_path):
    paths = draw_atlas(_synthetic(tmp_path, gears=(30.0, 33.1, 40.0)), tmp_path / "fig")
    names = sorted(p.name for p in paths)
    assert names == ["atlas_gear.png", "atlas_hand1.png", "atlas_hand2.png"]
    assert sorted(p.name for p in (tmp_path / "fig").iterdir()) == names  # nothing else left behind
    from brachiation_mj.render import atlas_figures
    from brachiation_mj.render.figure_files import DPI

    sizes = {
        "atlas_hand1.png": atlas_figures.MAP_SIZE_IN,
        "atlas_hand2.png": atlas_figures.MAP_SIZE_IN,
        "atlas_gear.png": atlas_figures.SWEEP_SIZE_IN,
    }
    for p in paths:
        img = mpimg.imread(p)
        w_in, h_in = sizes[p.name]
        assert img.shape == (round(h_in * DPI), round(w_in * DPI), 4)  # the whole figure, RGBA
    for p in paths[:2]:  # each hand's map marks the paper's point (0.7 s, X0) with a red star
        rgb = mpimg.imread(p)[..., :3]
        assert int(np.sum(np.all(np.abs(rgb - [1.0, 0.0, 0.0]) < 2 / 255, axis=-1))) >= 50


def test_each_figure_has_a_caption_saying_what_grey_means(tmp_path, monkeypatch):
    """Every map is drawn with :data:`MAP_CAPTION` under it (grey: no motor-feasible swing was
    found, or no posture reaches the gap), and the gear plot with its own caption."""
    from matplotlib.figure import Figure

    from brachiation_mj.render import atlas_figures

    texts: list[str] = []
    original = Figure.text

    def record(self, x, y, s, *args, **kwargs):
        texts.append(s)
        return original(self, x, y, s, *args, **kwargs)

    monkeypatch.setattr(Figure, "text", record)
    draw_atlas(_synthetic(tmp_path, gears=(30.0, 33.1)), tmp_path / "fig")
    assert texts.count(atlas_figures.MAP_CAPTION) == 2 and texts.count(atlas_figures.SWEEP_CAPTION) == 1
    assert "Grey: no such swing was found" in atlas_figures.MAP_CAPTION
    assert "no hanging posture reaches the gap" in atlas_figures.MAP_CAPTION
