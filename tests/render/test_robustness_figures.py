"""The robustness study's pictures: the sweep's lines and the grasp histograms, as PNGs."""

from __future__ import annotations

import matplotlib.image as mpimg
import numpy as np
from matplotlib.colors import to_rgb

from brachiation_mj.render.figure_files import DPI
from brachiation_mj.render.robustness_figures import HISTOGRAMS_SIZE_IN, SWEEP_SIZE_IN, plot_results, plot_sweep
from brachiation_mj.sim import scenario as sc
from brachiation_mj.studies.robustness import Episode, Result


def _has(img: np.ndarray, colour: str) -> bool:
    """Whether some pixel of ``img`` is ``colour`` (matplotlib's default line colours)."""
    return bool(np.any(np.all(np.abs(img[..., :3] - np.array(to_rgb(colour))) < 0.02, axis=-1)))


def _episode(k: int, status: str, time_s: float | None, speed: float | None) -> Episode:
    return Episode(k, k, "tvlqr", status, time_s, speed, 0.0, "", {})


def test_sweep_plot_draws_a_line_per_controller(tmp_path):
    table = {
        "factor": "friction",
        "meaning": "hook friction mu1 uniform in [0, L] N m s",
        "levels": [0.0, 0.04, 0.08],
        "episodes": 10,
        "seed": 1000,
        "success_rate": {"pd": [1.0, 0.6, 0.2], "tvlqr": [1.0, 1.0, 0.9]},
    }
    path = plot_sweep(table, tmp_path / "sweep.png")
    img = mpimg.imread(path)
    w_in, h_in = SWEEP_SIZE_IN
    assert img.shape == (round(h_in * DPI), round(w_in * DPI), 4)
    assert _has(img, "tab:blue") and _has(img, "tab:orange")  # pd and tvlqr


def test_results_histograms_count_the_grasps_only(tmp_path):
    # two grasps (0.60 s at 0.2 m/s, 0.62 s at 0.3 m/s) and a time-limit failure
    episodes = (
        _episode(0, "grasped", 0.60, 0.2),
        _episode(1, "grasped", 0.62, 0.3),
        _episode(2, "time_limit", None, None),
    )
    result = Result("tvlqr", "realistic", sc.REALISTIC, 0, episodes)
    assert result.grasp_times_s == [0.60, 0.62] and result.impact_speeds_mps == [0.2, 0.3]
    path = plot_results([result], tmp_path / "hist.png")
    img = mpimg.imread(path)
    w_in, h_in = HISTOGRAMS_SIZE_IN
    assert img.shape == (round(h_in * DPI), round(w_in * DPI), 4)
    assert np.mean(np.any(img[..., :3] < 0.9, axis=-1)) > 0.02  # drawn: axes, labels and bars
