"""Figures 3-7: files written atomically, readable PNGs with content, clear errors."""

from __future__ import annotations

import matplotlib.image as mpimg
import numpy as np
import pytest

from brachiation_mj.errors import ParameterError
from brachiation_mj.planning import paper_method as pm
from brachiation_mj.render import figures

NAMES = ["fig3_torques.png", "fig4_angles.png", "fig5_velocities.png", "fig6_accelerations.png", "fig7_stick.png"]


@pytest.fixture(scope="module")
def trajectory():
    return pm.build_trajectory(np.radians([34.35, 33.05, -12.92]))


def test_save_figures_writes_five_readable_pngs(trajectory, tmp_path):
    paths = figures.save_figures(trajectory, tmp_path / "out", prefix="paper_")
    assert [p.name for p in paths] == ["paper_" + n for n in NAMES]
    # nothing else left behind (no temporary files)
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == sorted(p.name for p in paths)
    sizes = [figures.TORQUES_SIZE_IN] + [figures.SERIES_SIZE_IN] * 3 + [figures.STICK_SIZE_IN]
    for p, (w_in, h_in) in zip(paths, sizes):
        img = mpimg.imread(p)
        # the whole figure, RGBA, at its size in inches times the resolution
        assert img.shape == (round(h_in * figures.DPI), round(w_in * figures.DPI), 4)
        # real drawing: a good share of non-white pixels, several distinct colours
        ink = np.mean(np.any(img[..., :3] < 0.9, axis=-1))
        assert 0.03 < ink < 0.9
        rgb = (img[..., :3] * 255).astype(np.int64)
        assert np.unique(rgb[..., 0] * 65536 + rgb[..., 1] * 256 + rgb[..., 2]).size > 50
    # each angle's curve is drawn in Figs. 4-6 (its joint's colour at the centre of a 1.8 pt line),
    # and Fig. 3 draws U2 and U3 in their joints' colours
    from matplotlib.colors import to_rgb

    def has(path, colour) -> bool:
        rgb = mpimg.imread(path)[..., :3]
        return int(np.sum(np.all(np.abs(rgb - np.array(to_rgb(colour))) < 2 / 255, axis=-1))) >= 100

    for p in paths[1:4]:
        assert all(has(p, c) for c in figures.JOINT_COLORS)
    assert has(paths[0], figures.JOINT_COLORS[1]) and has(paths[0], figures.JOINT_COLORS[2])


def test_envelope_drawn_is_the_motor_envelope(trajectory, tmp_path, monkeypatch):
    """Fig. 3 draws each motor's limits at that motor's own joint speed."""
    seen = []
    real = figures.motor_mod.torque_limits

    def spy(omega, *a, **k):
        seen.append(np.array(omega))
        return real(omega, *a, **k)

    monkeypatch.setattr(figures.motor_mod, "torque_limits", spy)
    figures.save_figures(trajectory, tmp_path)
    np.testing.assert_array_equal(seen[0], trajectory.qd[:, 1])  # U2 with theta2'
    later = [w for w in seen if not np.array_equal(w, trajectory.qd[:, 1])]
    np.testing.assert_array_equal(later[0], trajectory.qd[:, 2])  # U3 with theta3'
    assert all(np.array_equal(w, trajectory.qd[:, 2]) for w in later)


def test_bad_arguments(trajectory, tmp_path):
    with pytest.raises(ParameterError, match="Trajectory"):
        figures.save_figures("not a trajectory", tmp_path)
    with pytest.raises(ParameterError, match="'a/b'"):
        figures.save_figures(trajectory, tmp_path, prefix="a/b")
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(OSError):
        figures.save_figures(trajectory, blocker)
    assert blocker.read_text() == "x"
