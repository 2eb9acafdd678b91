"""Report section "The model against finite elements" (adeptsim.report.fe_check) from
``fecheck --replay`` artefacts: the cases of ``adeptsim reproduce`` (with Exudyn)
(:func:`adeptsim.study.reproduce.fecheck_runs`) are written as artefacts with given metrics
(no FE run: Exudyn is not needed), grouped back into runs and AMM variants by what each
artefact's case says, and the table and the verdict judge them against the issue's bounds."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from adeptsim.artifacts import Quantity, StageResult, write_artifact
from adeptsim.report.fe_check import fe_check_section, fe_runs
from adeptsim.report.index import build_index
from adeptsim.spec import load_case
from adeptsim.study import reproduce

CASES = Path(__file__).resolve().parents[1] / "cases" / "thesis"


def _side(rel_tq, rel_vib, formulation="linearised"):
    return {"mode": "replay", "n_elements": 4, "amm_formulation": formulation,
            "fe_peak_torque_nm": [10.0, 8.0], "fe_residual_vibration_m": 2e-5, "fe_hold_max_deviation_m": 3e-5,
            "fe_rms_accel_error_m_s2": 1.0, "amm_peak_torque_nm": [10.0 * (1 + rel_tq), 8.0],
            "amm_residual_vibration_m": 2e-5 * (1 + rel_vib), "amm_hold_max_deviation_m": 3e-5,
            "amm_rms_accel_error_m_s2": 1.1, "rel_peak_torque": [rel_tq, 0.0], "rel_residual_vibration": rel_vib}


def _write(root: Path, run: reproduce.Run, json: dict) -> Path:
    case = load_case(CASES / run.case, run.overrides)
    t = np.linspace(0.0, 0.5, 11)
    X = np.column_stack([t, t])
    ds = {"replay/t": Quantity(t, "s"), "replay/fe_tau": Quantity(np.ones((11, 2)), "N m"),
          "replay/amm_tau": Quantity(np.ones((11, 2)), "N m"), "replay/fe_X": Quantity(X, "m"),
          "replay/amm_X": Quantity(X + 1e-6, "m"), "replay/X_desired": Quantity(X, "m")}
    path = root / run.label.replace(" ", "_") / "fecheck.h5"
    return write_artifact(path, stage="fecheck", case_yaml=case.to_yaml(), case_hash=case.full_hash(),
                          identity="0" * 16, upstream={}, options=run.options,
                          result=StageResult(datasets=ds, json=json, attrs={"i_f": 6}))


def test_reproduce_fecheck_runs_are_the_issue_cases_with_the_three_amm_variants():
    runs = reproduce.fecheck_runs()
    assert len(runs) == 12 and {r.stage for r in runs} == {"fecheck"}
    assert all(r.options["replay"] and r.options["n_elements"] == 4 for r in runs)
    assert [bool(r.options.get("nonlinear")) for r in runs[:3]] == [False, False, True]
    assert [r.overrides[-1] for r in runs[:3]] == [f"robot.distal.n_bending_modes={n}" for n in (0, 2, 2)]


def test_section_groups_the_artefacts_and_judges_the_bounds(tmp_path):
    runs = reproduce.fecheck_runs(runs=("set1-poly7", "set2-trap8"))
    sides = {"bending_0": _side(0.12, 0.3), "bending_2": _side(0.01, 0.04),
             "bending_2_nonlinear": _side(0.03, 0.05, "nonlinear")}
    for r in runs:
        _write(tmp_path / "a", r, sides[r.label.split()[-1]])
    idx = build_index([tmp_path / "a"])
    grouped = fe_runs(idx)
    assert list(grouped) == ["set1-poly7", "set2-trap8"]
    assert all(sorted(v) == sorted(sides) for v in grouped.values())
    text = "\n".join(fe_check_section(idx, tmp_path / "rep", figures=True))
    assert "## The model against finite elements" in text
    assert "| set 1, poly7 | FE (4 el/link) | 10.00 / 8.00 |" in text
    assert "| set 2, trapezoid 1/8 | AMM, thesis (rigid distal bending) | 11.20 / 8.00 | +12.0 % / +0.0 % |" in text
    assert "linearised) AMM: peak torques within 1.0 %" in text and ": met)" in text
    assert "`simulate --nonlinear`): peak torques within 3.0 %" in text
    assert "off by up to 12.0 % in peak torque and 30.0 % in residual vibration" in text
    assert (tmp_path / "rep" / "figures" / "fe_check_set2-trap8.png").stat().st_size > 0


def test_no_replay_artefacts_no_section(tmp_path):
    run = reproduce.fecheck_runs(runs=("set1-poly7",), models=("bending_2",))[0]
    _write(tmp_path, run, _side(0.01, 0.04))          # the FE reference alone: no thesis-model row
    assert fe_check_section(build_index([tmp_path]), tmp_path / "rep") == []


def test_fe_runs_with_distal_bending_belong_to_no_thesis_study():
    """The FE check's simulate views (case folders under fecheck/) must not enter the thesis's
    tables: with distal bending modes a case is not the thesis's model; without, it is the
    chapter-4 case itself (the same identity, the same numbers)."""
    from adeptsim.artifacts import case_data
    from adeptsim.report.index import studies

    for r in reproduce.fecheck_runs():
        case = case_data(load_case(CASES / r.case, r.overrides).to_yaml())
        thesis = case_data(load_case(CASES / r.case, reproduce.PATHS["lame"] + r.overrides[:-1]).to_yaml())
        assert studies(thesis) == ((r.case.removesuffix(".yaml"),) if r.case == "set1.yaml" else ("set2", "set4"))
        assert studies(case) == (() if r.overrides[-1].endswith("=2") else studies(thesis))
