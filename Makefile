VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: test demo thesis bench install clean

$(PY):
	python3 -m venv $(VENV)

$(STAMP): $(PY) pyproject.toml
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

install: $(STAMP)

test: $(STAMP)
	$(PY) -m pytest

demo: $(STAMP)
	bash cases/demo.sh $(VENV)/bin/adeptsim

thesis: $(STAMP)
	$(PY) -m adeptsim.report.shaping --out outputs/thesis/artefacts/shaping
	$(VENV)/bin/adeptsim reproduce --out outputs/thesis

bench: $(STAMP)
	for b in bench/bench_*.py; do $(PY) $$b; done

clean:
	rm -rf $(VENV) outputs/*/
