"""The one way figures are written: atomically, at DPI, in the format of the file's suffix."""

from __future__ import annotations

import matplotlib.image as mpimg

from brachiation_mj.render.figure_files import DPI, pyplot, save_figure


def _figure(size_in=(4.0, 3.0)):
    plt = pyplot()
    fig, ax = plt.subplots(figsize=size_in)
    ax.plot([0.0, 1.0], [0.0, 1.0])
    return fig


def test_a_png_has_the_figure_size_times_dpi_and_nothing_is_left_behind(tmp_path):
    plt = pyplot()
    fig = _figure((4.0, 3.0))
    path = save_figure(fig, tmp_path / "out" / "line.png")
    assert path == tmp_path / "out" / "line.png"
    assert mpimg.imread(path).shape == (3 * DPI, 4 * DPI, 4)
    assert [p.name for p in path.parent.iterdir()] == ["line.png"]  # no temporary file
    assert not plt.fignum_exists(fig.number)  # closed


def test_the_suffix_names_the_format_and_none_means_png(tmp_path):
    assert save_figure(_figure(), tmp_path / "line.svg").read_text().lstrip().startswith("<?xml")
    assert save_figure(_figure(), tmp_path / "line").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
