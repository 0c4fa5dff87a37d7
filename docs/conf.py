"""Sphinx configuration of the brachiation_mj documentation site (``make docs``).

The site is Markdown (MyST) with the furo theme. Three parts are generated at build time, so
they follow the code: the API reference (autosummary, recursive over the package), the command
line reference (from the argparse parsers, ``_ext/cli_reference.py``) and the tasks' spaces
(from the environments themselves, ``_ext/task_spaces.py``). The tutorials in ``tutorials/`` are
sphinx-gallery scripts executed by the build against the installed package: a tutorial whose code
fails fails the build. ``BRACHIATION_MJ_DOCS_BUDGET=small`` runs them at a small budget (the
test suite's build, ``tests/test_docs.py``); ``full`` (the default, ``make docs``) at the budget
the pages describe.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))
os.environ.setdefault("MUJOCO_GL", "egl")

import brachiation_mj  # noqa: E402

project = "brachiation_mj"
author = "the brachiation_mj developers"
copyright = "the brachiation_mj developers"
release = brachiation_mj.__version__
version = release

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "sphinx_copybutton",
    "sphinx_gallery.gen_gallery",
    "cli_reference",
    "task_spaces",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
# The run logs of the speed work are kept beside the site's sources but are not pages of it.
# _generated holds fragments that pages include; tutorials/ the gallery's sources.
exclude_patterns = [
    "_build",
    "_generated",
    "atlas-speed.md",
    "speed-history.md",
    "rl_runs",
    "tutorials",
    "tutorials_gallery/*.ipynb",
    "tutorials_gallery/*.py",
    "tutorials_gallery/*.zip",
]
templates_path = ["_templates"]

myst_enable_extensions = ["colon_fence", "dollarmath", "amsmath", "deflist"]
myst_heading_anchors = 3

html_theme = "furo"
html_title = f"brachiation_mj {release}"
html_static_path: list[str] = []

# API reference: one page per module, the public names of each (autosummary's recursive mode
# finds the modules, so the reference follows the package's layout whatever it is).
autosummary_generate = True
autosummary_imported_members = False
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_preserve_defaults = True
napoleon_google_docstring = True
napoleon_numpy_docstring = True

BUDGET = os.environ.get("BRACHIATION_MJ_DOCS_BUDGET", "full")
if BUDGET not in ("small", "full"):
    raise ValueError(f"BRACHIATION_MJ_DOCS_BUDGET must be 'small' or 'full', got {BUDGET!r}")

sphinx_gallery_conf = {
    "examples_dirs": "tutorials",
    "gallery_dirs": "tutorials_gallery",
    "filename_pattern": r"/plot_",
    "run_stale_examples": True,  # a build always runs them: the pages show this build's results
    "download_all_examples": False,
    "remove_config_comments": True,
    "show_memory": False,
    "default_thumb_file": str(HERE / "stick_diagram.png"),
    "reset_modules": ("matplotlib",),
    "min_reported_time": 1e9,
}
