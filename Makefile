# The one entry point: make setup | test | demo | package | bench
# Every target works on a fresh machine; `make setup` (run by the others) installs what is missing.

PYTHON   ?= python3.11
CACHE    := $(or $(XDG_CACHE_HOME),$(HOME)/.cache)/io_scene_x
# Every Blender line users run: 4.2 LTS, 4.4, 4.5 LTS, 5.0 and the newest. The newest needs
# Python 3.13 (PATH or pyenv); a machine without it is told so, and CI fails on that.
VERSIONS := 5.0.1 4.2.23 4.4.0 4.5.18 5.3.1
# (pyenv's own 3.13 first: its shim on PATH fails unless 3.13 is the active version)
PYTHON_5.3.1 := $(or $(lastword $(wildcard $(shell pyenv root 2>/dev/null)/versions/3.13*/bin/python3.13)),$(shell command -v python3.13))
PYTHON_FOR    = $(if $(filter 5.3.1,$(1)),$(PYTHON_5.3.1),$(PYTHON))
# bpy 4.4.0's wheel is built against numpy 1 but does not pin it.
EXTRA_4.4.0  := numpy<2
BUILD    := build
MATRIX_CHECK := $(BUILD)/tested
VENV      = $(CACHE)/venv-bpy-$(1)
PY        = $(call VENV,$(1))/bin/python
PY5      := $(call PY,5.0.1)
# ruff is pinned: a newer one may bring new rules into the selected sets.
PACKAGES := numpy pytest hypothesis ruff==0.17.7
# tests/core also runs in a Python that has no bpy at all: the codec and the bpy-free packages
# must not need Blender.
CORE_VENV := $(CACHE)/venv-core
CORE_PY   := $(CORE_VENV)/bin/python

.PHONY: setup demo-setup assimp test lint demo package bench clean no-python-%

setup: $(foreach v,$(VERSIONS),$(if $(call PYTHON_FOR,$(v)),$(call VENV,$(v))/.stamp,no-python-$(v))) \
       $(CORE_VENV)/.stamp assimp

# The demo needs one Blender line and Assimp; `make test` sets up the rest.
demo-setup: $(call VENV,5.0.1)/.stamp assimp

assimp:
	@command -v assimp >/dev/null || { apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y assimp-utils; }

$(CORE_VENV)/.stamp: Makefile
	@mkdir -p $(CACHE)
	test -x $(CORE_PY) || $(PYTHON) -m venv $(CORE_VENV)
	$(CORE_PY) -m pip install --quiet numpy pytest hypothesis
	@touch $@

# The stamp makes a second run instant; an edit here (a new pin) makes pip run again.
$(CACHE)/venv-bpy-%/.stamp: Makefile
	@mkdir -p $(CACHE)
	test -x $(call PY,$*) || $(call PYTHON_FOR,$*) -m venv $(call VENV,$*)
	$(call PY,$*) -m pip install --quiet bpy==$* $(PACKAGES) $(if $(EXTRA_$*),"$(EXTRA_$*)")
	@touch $@

no-python-%:
	@echo "!! bpy $* needs Python 3.13, which this machine does not have: its tests will not run"

lint: setup
	$(call VENV,5.0.1)/bin/ruff check .

# pytest exits 5 when it collected nothing: that is a failure here too. Each version that
# passes leaves a stamp; scripts/check_matrix.py then fails loudly on any line of VERSIONS
# that did not run (locally a missing Python 3.13 is only a warning, in CI it fails).
test: lint
	@rm -rf $(MATRIX_CHECK); mkdir -p $(MATRIX_CHECK)
	@echo "== pytest tests/core without bpy"
	$(CORE_PY) -m pytest tests/core
	@for v in $(VERSIONS); do \
	  if [ ! -x $(call VENV,$$v)/bin/python ]; then echo "!! bpy $$v: no environment, not run"; continue; fi; \
	  echo "== pytest with bpy $$v"; \
	  $(call VENV,$$v)/bin/python -m pytest || exit 1; \
	  touch $(MATRIX_CHECK)/$$v; \
	done
	@$(PYTHON) scripts/check_matrix.py $(MATRIX_CHECK) $(VERSIONS)

# The main job on the bundled sample: codec info, an encoding conversion, import, .blend, preview;
# then a small asset library of the sample and its variants, with its contact sheet.
demo: demo-setup
	$(PY5) samples/main_job.py samples/sample.x
	$(PY5) samples/library_demo.py

package: setup
	@mkdir -p $(BUILD)
	$(PY5) scripts/ext_tool.py validate .
	$(PY5) scripts/ext_tool.py build --source-dir . --output-dir $(BUILD)

# Benchmarks are bench/bench_*.py; the other modules there are their helpers.
bench: setup
	@for f in bench/bench_*.py; do [ -e "$$f" ] || continue; echo "== $$f"; $(PY5) "$$f" || exit 1; done

clean:
	rm -rf $(BUILD) .pytest_cache .ruff_cache
