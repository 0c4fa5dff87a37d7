"""A command's progress bar: a ``tqdm`` bar on stderr as the library's
:class:`~brachiation_mj.checks.Progress`, closed when the work ends (or fails); none when the
command is quiet (``--json``)."""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterator
from typing import Any

from brachiation_mj.checks import Progress


@contextlib.contextmanager
def progress_bar(quiet: bool, **tqdm_options: Any) -> Iterator[Progress | None]:
    """A ``tqdm`` bar on stderr (``tqdm_options``: its ``desc``, ``unit``, ``total``, ...) as a
    Progress for the ``with`` block, closed on leaving it; None if ``quiet`` (tqdm not imported)."""
    if quiet:
        yield None
        return
    from tqdm import tqdm

    from brachiation_mj.checks import tqdm_progress

    with tqdm(file=sys.stderr, **tqdm_options) as bar:
        yield tqdm_progress(bar)


__all__ = ["progress_bar"]
