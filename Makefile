# brachiation_mj: `make demo` runs the main job, `make test` the tests.
# Both create .venv and install the project first; nothing needs typing before.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
export MUJOCO_GL ?= egl

.PHONY: demo test docs benchmark check-gl install clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# PyTorch (for the "rl" extra, Stable-Baselines3) comes first, as a CPU build: from PyTorch's CPU
# index by default, or from wherever TORCH_PIP_ARGS points pip (a local wheel folder through
# PIP_FIND_LINKS, as .ci/run does). Without this step pip would take a CUDA build of several GB.
TORCH_PIP_ARGS ?= torch --index-url https://download.pytorch.org/whl/cpu

# The demo needs the package alone; the tests need every extra.
$(VENV)/.installed-core: pyproject.toml setup.py brachiation_mj/suite/batched/kernel.c | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .
	touch $@

$(VENV)/.installed: pyproject.toml setup.py brachiation_mj/suite/batched/kernel.c | $(BIN)/python
	$(BIN)/python -m pip install --quiet $(TORCH_PIP_ARGS)
	$(BIN)/python -m pip install --quiet -e ".[test,gym,sweep,rl,docs,sysid]"
	touch $@

# The documentation site's tools (the docs extra) and what its tutorials run (the rl extra).
$(VENV)/.installed-docs: pyproject.toml setup.py brachiation_mj/suite/batched/kernel.c | $(BIN)/python
	$(BIN)/python -m pip install --quiet $(TORCH_PIP_ARGS)
	$(BIN)/python -m pip install --quiet -e ".[docs]"
	touch $@

install: $(VENV)/.installed

check-gl: $(VENV)/.installed-core
	@$(BIN)/python -m brachiation_mj.cli.glcheck

demo: $(VENV)/.installed-core check-gl
	$(BIN)/brachiation-mj demo --out outputs

# One pytest worker per core (pytest-xdist); a module's tests stay together, so a module's
# fixtures (the demo job's run) are built once. BRACHIATION_MJ_TEST_EXTRAS=1: a missing extra
# fails (tests/test_extras.py) instead of skipping the tests that need it. The lint, format
# and type checks (ruff, mypy: configured in pyproject.toml) come first.
test: $(VENV)/.installed
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy
	BRACHIATION_MJ_TEST_EXTRAS=1 $(BIN)/python -m pytest -q -n auto --dist loadscope

# The documentation site into docs/_build/html, warnings as errors; its tutorials run at the
# full budget (tests/test_docs.py builds it at the small one under make test).
docs: $(VENV)/.installed-docs
	BRACHIATION_MJ_DOCS_BUDGET=full $(BIN)/python -m sphinx -W --keep-going -b html docs docs/_build/html

benchmark: $(VENV)/.installed
	$(BIN)/python scripts/benchmark.py

clean:
	rm -rf $(VENV) outputs .pytest_cache docs/_build docs/tutorials_gallery docs/api/_autosummary
