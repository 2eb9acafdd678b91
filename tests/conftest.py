"""Shared fixtures: a scratch working directory with the thesis case files copied in."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from hypothesis import settings

REPO = Path(__file__).resolve().parents[1]
CASES = REPO / "cases"

settings.register_profile("adeptsim", derandomize=True, deadline=None, max_examples=60)
settings.load_profile("adeptsim")


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    """cwd = a fresh folder holding a copy of cases/ (outputs/ lands there)."""
    shutil.copytree(CASES, tmp_path / "cases")
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.fixture
def runner():
    from typer.testing import CliRunner

    return CliRunner()


@pytest.fixture
def counts(monkeypatch):
    """How many times each stage function runs: the registered functions wrapped (and the
    in-process API's memory cache emptied before and after, so that every run is counted)."""
    import functools
    from collections import Counter
    from dataclasses import replace

    from adeptsim import pipeline
    from adeptsim.study import evaluate as ev

    ev.clear_cache()
    n: Counter = Counter()
    for name in ("path", "profile", "ik", "modal", "simulate", "workspace"):
        st = pipeline.STAGES[name]

        @functools.wraps(st.run)  # the stage's options are its run's keyword-only parameters
        def counted(*a, _fn=st.run, _name=name, **k):
            n[_name] += 1
            return _fn(*a, **k)

        monkeypatch.setitem(pipeline.STAGES, name, replace(st, run=counted))
    yield n
    ev.clear_cache()
