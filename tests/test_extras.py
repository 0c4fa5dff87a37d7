"""`make test` installs the extras its tests need: every extra of pyproject.toml (``test``, ``gym``,
``sweep``, ``rl``, ``docs`` and ``sysid``).

Tests of the optional parts skip, naming the extra, where it is not installed (a plain
``pip install .`` user running pytest). Under ``make test`` (which sets
``BRACHIATION_MJ_TEST_EXTRAS=1``) a missing extra is a failure instead, so that a broken install
cannot pass CI as a row of skips. The extras are read from pyproject.toml, their one source.
"""

from __future__ import annotations

import os
import re
import tomllib
from importlib import metadata
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: The extras `make test` installs (Makefile: pip install -e ".[test,gym,sweep,rl,docs,sysid]").
MAKE_TEST_EXTRAS: tuple[str, ...] = ("test", "gym", "sweep", "rl", "docs", "sysid")


def _distributions(extra: str) -> list[str]:
    requirements = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"][extra]
    return [re.match(r"[A-Za-z0-9_.\-]+", r).group(0) for r in requirements]


def test_the_makefile_installs_these_extras():
    assert f'pip install --quiet -e ".[{",".join(MAKE_TEST_EXTRAS)}]"' in (ROOT / "Makefile").read_text()


@pytest.mark.skipif(
    os.environ.get("BRACHIATION_MJ_TEST_EXTRAS") != "1",
    reason="checked under make test, which sets BRACHIATION_MJ_TEST_EXTRAS=1",
)
def test_make_test_has_every_extra_its_tests_need():
    missing = []
    for extra in MAKE_TEST_EXTRAS:
        for name in _distributions(extra):
            try:
                metadata.version(name)
            except metadata.PackageNotFoundError:
                missing.append(f"{name} (extra {extra!r})")
    assert missing == [], f"make test runs without {', '.join(missing)}: reinstall (rm -rf .venv && make test)"
