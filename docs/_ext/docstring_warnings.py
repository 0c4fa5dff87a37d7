"""Sphinx extension: the package's docstring warnings, listed apart from the site's own.

While ``docstring_warnings_tolerated`` (conf.py) is True, a warning whose location is a
docstring (autodoc reports it as ``FILE:docstring of NAME``) is written to
``<outdir>/docstring-warnings.txt`` instead of the warning stream, so it does not fail a ``-W``
build; every other warning (the site's pages, a module that fails to import) still does. Set it
to False and docstring warnings are warnings like any other.
"""

from __future__ import annotations

import logging
from pathlib import Path

from sphinx.application import Sphinx
from sphinx.util.logging import WarningStreamHandler

_FILE = "docstring-warnings.txt"


def _location(record: logging.LogRecord) -> str:
    location = getattr(record, "location", None)
    if isinstance(location, tuple):
        source, line = (tuple(location) + (None, None))[:2]
        return f"{source}:{line}" if line is not None else str(source)
    return "" if location is None else str(getattr(location, "source", None) or location)


class DocstringWarnings(logging.Filter):
    """Keeps the warnings located in a docstring out of the warning stream while enabled."""

    def __init__(self, app: Sphinx) -> None:
        super().__init__()
        self.app = app
        self.kept: list[str] = []

    def filter(self, record: logging.LogRecord) -> bool:
        if record.levelno < logging.WARNING or not self.app.config.docstring_warnings_tolerated:
            return True
        where = _location(record)
        if "docstring of " not in where:
            return True
        try:
            message = record.getMessage()
        except (TypeError, ValueError):
            message = str(record.msg)
        self.kept.append(f"{where}: {message}")
        return False


def _write(app: Sphinx, exception: BaseException | None, keeper: DocstringWarnings) -> None:
    path = Path(app.outdir) / _FILE
    path.write_text("".join(f"{line}\n" for line in sorted(set(keeper.kept))))
    if keeper.kept:
        logging.getLogger("sphinx.docstring_warnings").info(
            "%d docstring warnings tolerated (docstring_warnings_tolerated in conf.py), listed in %s",
            len(set(keeper.kept)),
            path,
        )


def setup(app: Sphinx) -> dict:
    app.add_config_value("docstring_warnings_tolerated", True, "env", bool)
    keeper = DocstringWarnings(app)
    for handler in logging.getLogger("sphinx").handlers:
        if isinstance(handler, WarningStreamHandler):
            handler.filters.insert(0, keeper)  # before -W's filter, which raises
    app.connect("build-finished", lambda a, exc: _write(a, exc, keeper))
    return {"parallel_read_safe": False, "parallel_write_safe": True}
