"""The report chapter "Beyond the thesis: vibration suppression" (issue 10) is regenerated here
from the elastic simulation (a reduced set: set 2, bang-bang, unshaped and ZVD) and rendered;
its numbers must be those of `adeptsim simulate` for the same case."""

from __future__ import annotations

import json

import pytest

from adeptsim.report.shaping import DAMPED, LAWS, TITLE, VARIANTS, compute, shaping_section
from adeptsim.spec import load_case
from adeptsim.study.evaluate import evaluate


def test_damped_settings_are_a_valid_case():
    c = load_case("cases/thesis/set2.yaml", LAWS["bangbang"] + DAMPED)
    assert c.simulation.damping_ratio == 0.01 and c.simulation.settle_band == 2e-5


def test_chapter_is_regenerated_and_matches_simulate(tmp_path):
    variants = [v for v in VARIANTS if v[0] in ("none", "zvd")]
    src = compute(tmp_path / "shaping", sets=("set2",), laws=("bangbang",), variants=variants, damped=False,
                  ratios=())
    data = json.loads(src.read_text())
    assert [r["shaper"] for r in data["rows"]] == ["none", "zvd"]
    for row in data["rows"]:
        sim = evaluate("cases/thesis/set2.yaml", overrides=row["overrides"])
        assert row["residual_vibration_m"] == pytest.approx(sim["residual_vibration_m"], rel=1e-9)
        assert row["max_torque_nm"] == pytest.approx(max(sim["max_torque_nm"]), rel=1e-9)
        assert row["shaper_duration_s"] == pytest.approx(sim["shaper_duration_s"], rel=1e-12)
    lines = shaping_section([tmp_path], tmp_path, figures=True)
    text = "\n".join(lines)
    assert lines[0] == f"## {TITLE}" and "### set2" in text
    none, zvd = data["rows"]
    cut = 100 * (1 - zvd["residual_vibration_m"] / none["residual_vibration_m"])
    assert f"| {cut:.1f} % |" in text
    assert (tmp_path / "figures" / "shaping_residuals.png").exists()


def test_no_results_no_chapter(tmp_path):
    assert shaping_section([tmp_path], tmp_path) == []
