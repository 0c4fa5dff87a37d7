"""How every matplotlib figure of the package is drawn and written.

matplotlib on the Agg backend, imported on first use (:func:`pyplot`), and a figure written to a
file atomically at one resolution (:data:`DPI`), in the format its suffix names
(:func:`save_figure`). The figure modules (:mod:`~brachiation_mj.render.figures`,
:mod:`~brachiation_mj.render.atlas_figures`, :mod:`~brachiation_mj.render.protocol_plot`,
:mod:`~brachiation_mj.render.robustness_figures`) draw their figures and write them here.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from brachiation_mj.atomic import atomic_path

#: Resolution of the figure files (pixels per inch of the figure sizes).
DPI: int = 110


def pyplot() -> Any:
    """matplotlib's pyplot on the Agg backend (imported on first use)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig: Any, path: str | Path) -> Path:
    """Write ``fig`` to ``path`` (atomically, at :data:`DPI`; the format of its suffix, PNG
    without one), close it and return the path."""
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=path.suffix.lstrip(".") or "png", dpi=DPI)
    pyplot().close(fig)
    return path


__all__ = ["DPI", "pyplot", "save_figure"]
