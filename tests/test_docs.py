"""The documentation site builds with warnings as errors, its tutorials run, and its benchmarks
page is the one its results give.

The build runs on a copy of docs/ (sphinx-gallery writes its pages into the source folder) at
the small tutorial budget (BRACHIATION_MJ_DOCS_BUDGET=small), against this checkout's package.
Needs the docs extra; under make test (BRACHIATION_MJ_TEST_EXTRAS=1) a missing one fails.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
GENERATED = ("_build", "_generated", "tutorials_gallery", "api/_autosummary")


def _need_sphinx() -> None:
    try:
        import furo  # noqa: F401
        import myst_parser  # noqa: F401
        import sphinx  # noqa: F401
        import sphinx_gallery  # noqa: F401
    except ImportError as exc:
        if os.environ.get("BRACHIATION_MJ_TEST_EXTRAS") == "1":
            raise
        pytest.skip(f"needs the docs extra (pip install 'brachiation_mj[docs]'): {exc}")


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    _need_sphinx()
    work = tmp_path_factory.mktemp("site")
    shutil.copytree(
        ROOT / "docs",
        work / "docs",
        ignore=lambda d, names: [n for n in names if (Path(d) / n).relative_to(ROOT / "docs").as_posix() in GENERATED],
    )
    for name in ("pyproject.toml", "CHANGELOG.md"):
        shutil.copy(ROOT / name, work / name)
    env = dict(
        os.environ,
        BRACHIATION_MJ_DOCS_BUDGET="small",
        MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"),
        PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
    )
    out = work / "html"
    run = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html", str(work / "docs"), str(out)],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, f"sphinx -W failed:\n{run.stderr[-6000:]}"
    return out


@pytest.mark.slow
def test_every_page_is_built(site):
    for page in (
        "index",
        "getting-started",
        "guide/robot",
        "guide/planning",
        "guide/controllers",
        "guide/tasks/index",
        "guide/ladder",
        "guide/robustness",
        "guide/atlas",
        "guide/rl",
        "guide/rendering",
        "guide/cli",
        "api/index",
        "benchmarks",
        "background/paper",
        "background/model",
        "contributing",
        "changelog",
    ):
        assert (site / f"{page}.html").is_file(), page


@pytest.mark.slow
def test_a_page_per_task(site):
    from brachiation_mj import suite

    for _domain, task in suite.ALL_TASKS:
        html = (site / "guide" / "tasks" / f"{task}.html").read_text()
        for section in (
            "Action space",
            "Observation space",
            "Rewards",
            "Starting state",
            "Episode end",
            "Arguments",
            "Version history",
        ):
            assert section in html, (task, section)


@pytest.mark.slow
def test_the_cli_reference_has_every_command(site):
    from brachiation_mj.cli.main import COMMANDS

    html = (site / "guide" / "cli.html").read_text()
    for command in COMMANDS:
        assert f'id="cli-{command}"' in html, command


@pytest.mark.slow
def test_the_tutorials_ran(site):
    for name in ("plot_plan_track_render", "plot_train_policy", "plot_robustness_sweep"):
        html = (site / "tutorials_gallery" / f"{name}.html").read_text()
        assert "sphx-glr-script-out" in html, name  # the page shows the run's output


@pytest.mark.slow
def test_the_api_reference_covers_the_subpackages(site):
    pages = {p.stem for p in (site / "api" / "_autosummary").glob("*.html")}
    for module in ("brachiation_mj.robot", "brachiation_mj.planning", "brachiation_mj.suite", "brachiation_mj.render"):
        assert module in pages, module


def test_the_benchmarks_page_is_its_results():
    run = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "benchmarks_page.py"), "--check"], capture_output=True, text=True
    )
    assert run.returncode == 0, run.stderr
