"""The report chapter "Beyond the thesis: vibration suppression" from stage artefacts: a reduced
set of its runs (set 2, bang-bang, unshaped and ZVD; the sensitivity at r = 1 only) goes
through the reproduce runner into a folder (``shaping`` and ``shape`` artefacts), and the
chapter rendered over that folder must show the numbers of ``adeptsim simulate`` for the same
cases (an independent run of another stage)."""

from __future__ import annotations

from pathlib import Path

import pytest

from adeptsim.artifacts import read_artifact
from adeptsim.report.index import build_index
from adeptsim.report.shaping import TITLE, chapter_rows, sensitivity_of, shaping_section
from adeptsim.stages.shaping_stage import DAMPED
from adeptsim.study import reproduce
from adeptsim.study.evaluate import evaluate

CASES = Path(__file__).resolve().parents[1] / "cases" / "thesis"
pytestmark = pytest.mark.xdist_group("test_shaping_report")
DAMPED_SETS = [f"simulation.{k}={v}" for k, v in DAMPED.items()]


def test_reproduce_runs_the_whole_chapter():
    runs = reproduce.shaping_runs()
    rows = [r for r in runs if r.stage == "shaping"]
    assert len(rows) == 3 * 3 * 7 and len({r.label for r in rows}) == len(rows)
    assert all(r.folder == reproduce.SHAPING_FOLDER and "damping_ratio" not in r.options for r in rows)
    assert [r.label for r in rows if r.options.get("history")] == [
        f"shaping set2 {law} {v}" for law in reproduce.SHAPING_LAWS for v in ("none", "zvd")]
    (sens,) = [r for r in runs if r.stage == "shape"]
    assert sens.case == "set2.yaml" and sens.overrides == ["profile.law=bangbang"] and sens.options == {}
    labels = [r.label for r in reproduce.thesis_runs()]
    assert all(r.label in labels for r in runs) and len(labels) == len(set(labels))


@pytest.fixture(scope="module")
def chapter(tmp_path_factory):
    root = tmp_path_factory.mktemp("shaping") / "artefacts"
    variants = [v for v in reproduce.SHAPING_VARIANTS if v[0] in ("none", "zvd")]
    runs = reproduce.shaping_runs(("set2",), ("bangbang",), variants, sensitivity=False)
    runs[1].options["damping_ratio"] = 0.0           # the ZVD row without its damped run (time)
    runs.append(reproduce.Run("shape", "set2.yaml", ["profile.law=bangbang"], {"shapers": ["zv"], "ratios": [1.0]},
                              label="sensitivity", folder=reproduce.SHAPING_FOLDER))
    paths = reproduce.execute_all(runs, CASES, root)
    return root, runs, paths


def test_rows_are_the_simulate_metrics_of_the_same_cases(chapter):
    root, runs, _ = chapter
    rows = chapter_rows(build_index([root]))
    assert [(r["set"], r["law"], r["shaper"]) for r in rows] == [("set2", "bangbang", "none"),
                                                                   ("set2", "bangbang", "zvd")]
    for row, run in zip(rows, runs):
        sim = evaluate(CASES / run.case, overrides=run.overrides)   # set 2 is undamped: the same run
        assert row["residual_vibration_m"] == pytest.approx(sim["residual_vibration_m"], rel=1e-12)
        assert row["max_torque_nm"] == pytest.approx(max(sim["max_torque_nm"]), rel=1e-12)
        assert row["shaper_duration_s"] == pytest.approx(sim["shaper_duration_s"], rel=1e-12)
        assert "history" in row and row["history"]["t"][0] == 0.0
    damped = evaluate(CASES / runs[0].case, overrides=runs[0].overrides + DAMPED_SETS)
    assert rows[0]["settling_time_1pct_s"] == pytest.approx(damped["settling_time_s"], rel=1e-12)
    assert "settling_time_1pct_s" not in rows[1]
    assert rows[1]["residual_vibration_m"] < 0.01 * rows[0]["residual_vibration_m"]   # ZVD cancels the ringing


def test_chapter_renders_from_the_artefacts(chapter, tmp_path):
    root, _, _ = chapter
    idx = build_index([root])
    lines = shaping_section(idx, tmp_path, figures=True)
    text = "\n".join(lines)
    none, zvd = chapter_rows(idx)
    assert lines[0] == f"## {TITLE}" and "### set2" in text
    cut = 100 * (1 - zvd["residual_vibration_m"] / none["residual_vibration_m"])
    assert f"| {cut:.1f} % |" in text
    sens = sensitivity_of(idx)
    assert sens["case"] == "set2, bangbang" and sens["ratios"] == [1.0]
    assert sens["shapers"]["zv"]["relative_residual"][0] < 0.2     # ZV at its design frequency
    assert f"| zv | {sens['shapers']['zv']['relative_residual'][0]:.3f} |" in text
    assert (tmp_path / "figures" / "shaping_residuals.png").exists()
    assert (tmp_path / "figures" / "shaping_sensitivity.png").exists()


def test_a_second_run_reuses_the_stored_rows(chapter):
    root, runs, paths = chapter
    before = [read_artifact(p).identity for p in paths]
    stamps = [p.stat().st_mtime_ns for p in paths]
    again = reproduce.execute_all(runs, CASES, root)
    assert again == paths and [p.stat().st_mtime_ns for p in again] == stamps
    assert [read_artifact(p).identity for p in again] == before


def test_a_refused_case_is_reported_in_its_row(tmp_path):
    run = reproduce.Run("shaping", "set2.yaml", ["profile.law=bangbang",
                        "profile.shaper={type: zv, modes: [1, 40], space: task}"], {"damping_ratio": 0.0},
                        label="bad", folder="shaping")
    reproduce.execute(run, CASES, tmp_path)          # the law refuses mode 40: a row with its error
    (row,) = chapter_rows(build_index([tmp_path]))
    assert "mode 40 does not exist" in row["error"]
    assert "failed: " in "\n".join(shaping_section(build_index([tmp_path]), tmp_path, figures=False))


def test_no_artefacts_no_chapter(tmp_path):
    (tmp_path / "set2").mkdir()
    evaluate(CASES / "set2.yaml", stage="profile", write=True, out_root=tmp_path)
    assert shaping_section(build_index([tmp_path]), tmp_path) == []
