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
