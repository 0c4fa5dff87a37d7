# brachiation_mj: `make demo` runs the main job, `make test` the tests.
# Both create .venv and install the project first; nothing needs typing before.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
export MUJOCO_GL ?= egl

.PHONY: demo test benchmark check-gl install clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(VENV)/.installed: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e ".[test,gym,sweep]"
	# The "rl" extra (Stable-Baselines3) brings PyTorch: installed only where a CPU wheel lies on
	# disk (754 MB in the venv); pip would otherwise fetch a CUDA build of several GB. Without it
	# the tests that need Stable-Baselines3 skip, saying so.
	wheel=$$(ls /opt/wheels/torch-*+cpu-cp311-*.whl 2>/dev/null | head -n 1); \
	if [ -n "$$wheel" ]; then $(BIN)/python -m pip install --quiet "$$wheel" && \
	  $(BIN)/python -m pip install --quiet -e ".[rl]"; fi
	touch $@

install: $(VENV)/.installed

check-gl: $(VENV)/.installed
	@$(BIN)/python -m brachiation_mj.cli.glcheck

demo: $(VENV)/.installed check-gl
	$(BIN)/brachiation-mj demo --out outputs

# One pytest worker per core (pytest-xdist); a module's tests stay together, so a module's
# fixtures (the demo job's run) are built once. BRACHIATION_MJ_TEST_EXTRAS=1: a missing extra
# fails (tests/test_extras.py) instead of skipping the tests that need it.
test: $(VENV)/.installed
	BRACHIATION_MJ_TEST_EXTRAS=1 $(BIN)/python -m pytest -q -n auto --dist loadscope

benchmark: $(VENV)/.installed
	$(BIN)/python scripts/benchmark.py

clean:
	rm -rf $(VENV) outputs .pytest_cache
