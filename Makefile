# The one entry point: make setup | test | demo | package | bench
# Every target works on a fresh machine; `make setup` (run by the others) installs what is missing.

PYTHON   ?= python3.11
CACHE    := $(or $(XDG_CACHE_HOME),$(HOME)/.cache)/io_scene_x
VERSIONS := 5.0.1 4.2.23
VENV      = $(CACHE)/venv-bpy-$(1)
PY        = $(call VENV,$(1))/bin/python
PY5      := $(call PY,5.0.1)
# ruff is pinned: a newer one may bring new rules into the selected sets.
PACKAGES := numpy pytest hypothesis ruff==0.17.7
BUILD    := build

.PHONY: setup test lint demo package bench clean

setup: $(foreach v,$(VERSIONS),$(call VENV,$(v))/.stamp)
	@command -v assimp >/dev/null || { apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y assimp-utils; }

# The stamp makes a second run instant; an edit here (a new pin) makes pip run again.
$(CACHE)/venv-bpy-%/.stamp: Makefile
	@mkdir -p $(CACHE)
	test -x $(call PY,$*) || $(PYTHON) -m venv $(call VENV,$*)
	$(call PY,$*) -m pip install --quiet bpy==$* $(PACKAGES)
	@touch $@

lint: setup
	$(call VENV,5.0.1)/bin/ruff check .

# pytest exits 5 when it collected nothing: that is a failure here too.
test: lint
	@for v in $(VERSIONS); do \
	  echo "== pytest with bpy $$v"; \
	  $(call VENV,$$v)/bin/python -m pytest || exit 1; \
	done

# The main job on the bundled sample: codec info, an encoding conversion, import, .blend, preview.
demo: setup
	$(PY5) samples/main_job.py samples/sample.x

package: setup
	@mkdir -p $(BUILD)
	$(PY5) scripts/ext_tool.py validate .
	$(PY5) scripts/ext_tool.py build --source-dir . --output-dir $(BUILD)

# Benchmarks are bench/bench_*.py; the other modules there are their helpers.
bench: setup
	@for f in bench/bench_*.py; do [ -e "$$f" ] || continue; echo "== $$f"; $(PY5) "$$f" || exit 1; done

clean:
	rm -rf $(BUILD) .pytest_cache .ruff_cache
