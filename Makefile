VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: test test-slow demo thesis bench install docs clean

$(PY):
	python3 -m venv $(VENV)

# uv (from PyPI) installs the dependencies in parallel, several times faster than pip on
# this project's many wheels; pip stays the fallback.  setup.py builds the C engine.
$(STAMP): $(PY) pyproject.toml setup.py $(wildcard src/adeptsim/dynamics/engine/*.[ch])
	$(PY) -m pip install --quiet uv && $(VENV)/bin/uv pip install --quiet --compile-bytecode --python $(PY) -e '.[test]' \
	  || $(PY) -m pip install --quiet -e '.[test]'
	$(PY) -m compileall -q src   # byte-code at install: a shell with PYTHONDONTWRITEBYTECODE set never caches it
	touch $(STAMP)

install: $(STAMP)

# the documentation site: the docs extra (MkDocs, Material, mkdocstrings) on top of the install,
# then a strict build (a broken link, a missing page or a docstring mkdocstrings cannot read fails
# it) into build/site, which is git-ignored; `$(VENV)/bin/mkdocs serve` previews it.
DOCS_STAMP := $(VENV)/.installed-docs

$(DOCS_STAMP): $(STAMP) pyproject.toml
	$(VENV)/bin/uv pip install --quiet --python $(PY) -e '.[docs]' \
	  || $(PY) -m pip install --quiet -e '.[docs]'
	touch $(DOCS_STAMP)

docs: $(DOCS_STAMP)
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict --site-dir build/site   # (that variable: no Material end-of-life banner)

# two workers (pytest-xdist), one module's tests on one worker so its shared fixtures run once.
# `make test`: every test but those marked slow (process, cluster and whole-study runs: Ctrl-C
# of a sweep, dead Dask workers, real optimize studies, FE replays); `make test-slow`: those.
# CI runs both (.ci/run).
# compileall first: a source edited since the install would otherwise be compiled again by every
# test subprocess (nothing is cached where PYTHONDONTWRITEBYTECODE is set); a no-op when fresh.
# ADEPTSIM_REQUIRE_ENGINE=1 (here and for the install these targets trigger): a failed build of
# the C engine fails the install (setup.py) and the tests that need the engine fail instead of
# skipping; `make test ADEPTSIM_REQUIRE_ENGINE=0` runs without a C compiler (numpy recurrence).
test test-slow: export ADEPTSIM_REQUIRE_ENGINE ?= 1

test: $(STAMP)
	$(PY) -m compileall -q src
	$(PY) -m pytest -n 2 --dist loadgroup -m "not slow"

test-slow: $(STAMP)
	$(PY) -m compileall -q src
	$(PY) -m pytest -n 2 --dist loadgroup -m slow

demo: $(STAMP)
	bash cases/demo.sh $(VENV)/bin/adeptsim

thesis: $(STAMP)
	$(VENV)/bin/adeptsim reproduce --studies --out outputs/thesis

bench: $(STAMP)
	for b in bench/bench_*.py; do $(PY) $$b; done

clean:
	rm -rf $(VENV) outputs/*/
