"""The residual figure of an ``optimize`` study reads ``simulate`` artefacts: the study writes
the best design and its shaper counterpart through the pipeline into ``<out>/designs``
(:func:`adeptsim.study.optimize_run.residual_designs`), and those artefacts are the runs of
``adeptsim simulate`` for the same designs (an independent call of the stage)."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from adeptsim.artifacts import read_artifact
from adeptsim.spec import Case
from adeptsim.study.evaluate import evaluate
from adeptsim.study.optimize_results import Results, TrialRow, design_data
from adeptsim.study.optimize_run import DESIGNS, residual_designs

CASE = Path(__file__).resolve().parents[1] / "cases" / "optimize" / "adept_6kg.yaml"


def _results(params: dict) -> Results:
    row = TrialRow(number=3, state="COMPLETE", params=params, metrics={"total_time": 0.5, "max_torque": 50.0},
                   constraints=[-1.0], values=[0.5])
    return Results(objectives=["total_time"], constraint_names=["max_torque_nm"], rows=[row], best=row)


def test_residual_figure_reads_the_designs_simulate_artefacts(tmp_path):
    case = Case.model_validate(yaml.safe_load(CASE.read_text()))
    params = {"profile.law": "poly7", "profile.cycle_time": 0.43, "profile.shaper.type": "zv"}
    res = _results(params)
    designs = residual_designs(case, res, tmp_path)
    assert [d[0] for d in designs] == ["best design (zv shaper)", "same design, unshaped"]
    for (label, path, why), p in zip(designs, (params, {**params, "profile.shaper.type": "none"})):
        assert why == "" and DESIGNS in path.parts
        art = read_artifact(path, "simulate")
        sim = evaluate(design_data(case, p), stage="simulate")
        assert art.json["residual_vibration_m"] == pytest.approx(sim["residual_vibration_m"], rel=1e-12)
    a, b = (read_artifact(d[1], "simulate").json["residual_vibration_m"] for d in designs)
    assert a < b                                            # the shaper cuts the residual
    stamps = [d[1].stat().st_mtime_ns for d in designs]
    assert [d[1].stat().st_mtime_ns for d in residual_designs(case, res, tmp_path)] == stamps   # reused

    from adeptsim.plot.optimize_figures import draw_all

    paths = draw_all(case, res, [], tmp_path, designs)
    assert [p.name for p in paths] == ["pareto.png", "history.png", "residual.png"]
    assert all(p.stat().st_size > 0 for p in paths)


def test_no_best_design_no_artefacts(tmp_path):
    case = Case.model_validate(yaml.safe_load(CASE.read_text()))
    res = Results(objectives=["total_time"], constraint_names=[], rows=[], best=None)
    assert residual_designs(case, res, tmp_path) == []
    assert not (tmp_path / DESIGNS).exists()
