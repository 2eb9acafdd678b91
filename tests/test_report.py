"""report / collect / reproduce over artefacts: tables, verdicts, CSV and bad input."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import h5py
import pytest

from adeptsim.cli import app

CH3 = "cases/thesis/chapter3.yaml"


def run(runner, *args):
    return runner.invoke(app, [str(a) for a in args])


def one_error_line(res, *needles):
    assert res.exit_code == 2, (res.exit_code, res.stdout, res.stderr)
    lines = [ln for ln in res.stderr.splitlines() if "error:" in ln]
    assert len(lines) == 1 and "Traceback" not in res.stderr, res.stderr
    for n in needles:
        assert n in lines[0], (n, lines[0])


def test_collect_one_row_per_run(workdir, runner):
    for tf in (0.5, 1.0, 2.0):
        assert run(runner, "profile", CH3, "--set", "name=sw", "--set", f"profile.cycle_time={tf}").exit_code == 0
    files = sorted(Path("outputs").glob("sw-*/profile.h5"))
    assert len(files) == 3
    res = run(runner, "collect", *files, "--csv", "out.csv")
    assert res.exit_code == 0, res.stderr
    rows = list(csv.DictReader(open("out.csv")))
    assert len(rows) == 3
    speeds = sorted((float(r["profile.cycle_time"]), float(r["max_speed_m_s"])) for r in rows)
    # the peak speed scales as 1/t_f (same path and law): an invariant, not a stored value
    assert speeds[0][1] * 0.5 == pytest.approx(speeds[1][1] * 1.0, rel=1e-9)
    assert speeds[2][1] * 2.0 == pytest.approx(speeds[1][1] * 1.0, rel=1e-9)


def test_collect_refuses_mixed_stages_and_empty(workdir, runner):
    run(runner, "profile", CH3)
    one_error_line(run(runner, "collect", "outputs"), "a mix of stages", "--stage")
    res = run(runner, "collect", "outputs", "--stage", "path")
    assert res.exit_code == 0 and len(res.stdout.strip().splitlines()) == 2
    Path("empty").mkdir()
    one_error_line(run(runner, "collect", "empty"), "no artefacts")
    one_error_line(run(runner, "collect", "nowhere"), "nowhere", "no such file")
    one_error_line(run(runner, "collect", "outputs", "--stage", "bogus"), "--stage", "unknown stage")


def test_report_refuses_bad_artefacts(workdir, runner):
    one_error_line(run(runner, "report", "nowhere", "--no-figures"), "no such file")
    Path("d").mkdir()
    one_error_line(run(runner, "report", "d", "--no-figures"), "no artefacts")
    run(runner, "path", CH3, "-o", "d/p.h5")
    with h5py.File("d/p.h5", "a") as f:
        f.attrs["schema_version"] = 99
    one_error_line(run(runner, "report", "d", "--no-figures"), "schema version 99")
    Path("d/p.h5").write_bytes(b"garbage")
    one_error_line(run(runner, "report", "d", "--no-figures"), "not an HDF5")


def test_report_chapter3_tables(workdir, runner):
    """The chapter-3 matrix through the CLI, then the report: Tables 3.1 and 3.4 reproduced."""
    paths = {"lame": [], "clothoid": ["--set", "path.blend.type=clothoid"], "polar": ["--set", "path.blend.type=polar"]}
    laws = {"poly7": [], "bangbang": ["--set", "profile.law=bangbang"],
            "t4": ["--set", "profile.law=trapezoid", "--set", "profile.accel_fraction=0.25"],
            "t8": ["--set", "profile.law=trapezoid", "--set", "profile.accel_fraction=0.125"]}
    for p in paths.values():
        for law in laws.values():
            assert run(runner, "profile", CH3, "--set", "sampling.rate=2000", *p, *law).exit_code == 0
    run(runner, "path", CH3, "--set", "path.blend.e=0.0445")
    res = run(runner, "report", "outputs", "--out", "rep", "--no-figures", "--json")
    assert res.exit_code == 0, res.stderr
    summary = json.loads(res.stdout)
    assert summary["tables"]["3.4"] == "reproduced"
    assert summary["tables"]["3.1"] == "reproduced"
    text = Path("rep/REPORT.md").read_text()
    assert "Table 3.4" in text and "0.84068" in text
    rows = list(csv.DictReader(open("rep/tables/table_3_4.csv")))
    assert len(rows) == 24 and all(r["thesis"] for r in rows)
