"""Report section "Time-optimal on the elastic robot" (adeptsim.report.elastic_section).

A small instance of what ``adeptsim reproduce`` runs for it (set 2 under its motor limits:
time_optimal, elastic_optimal at 50 shooting intervals, the thesis's 7th-degree law), through
the reproduce runner into a folder; the report is built over that folder and its table is
checked against the artefacts' JSON, and the report is checked not to load the dynamics.
"""

from __future__ import annotations

import csv
import math
import re
from pathlib import Path

import pytest

from adeptsim.artifacts import read_artifact
from adeptsim.study import reproduce
from adeptsim.report.elastic_section import CSV_NAME, HEADER, TITLE
from conftest import modules_loaded

CASES = Path(__file__).resolve().parents[1] / "cases" / "thesis"
pytestmark = pytest.mark.xdist_group("test_report_elastic")


def test_reproduce_runs_the_section_for_sets_1_to_3_under_one_table_of_limits():
    runs = reproduce.elastic_runs()
    assert [r.case for r in runs] == [f"set{k}.yaml" for k in (1, 2, 3) for _ in range(4)]
    assert all(r.stage == "simulate" and r.folder == reproduce.ELASTIC_FOLDER for r in runs)
    for r in runs:
        s = r.case.removesuffix(".yaml")
        assert reproduce._motors(reproduce.MOTORS[s]) in r.overrides
        assert set(reproduce.PATHS["lame"]) <= set(r.overrides)
    laws = [[o for o in r.overrides if o.startswith(("profile.law", "profile.shaper", "profile.max_jerk"))]
            for r in runs[:4]]
    assert laws == [["profile.law=time_optimal"], ["profile.law=time_optimal", reproduce.SHAPER],
                    ["profile.law=time_optimal", "profile.max_jerk=750"], ["profile.law=elastic_optimal"]]
    assert runs[0].overrides[-2] == "robot.motors={max_torque: [36, 36], max_speed: [30, 30]}"
    labels = [r.label for r in reproduce.thesis_runs()]
    assert all(r.label in labels for r in runs)
    assert len(labels) == len(set(labels))


def test_section_module_does_not_import_the_dynamics():
    assert modules_loaded("import adeptsim.report.elastic_section, adeptsim.report.build",
                          ("adeptsim.dynamics", "adeptsim.model", "adeptsim.stages", "adeptsim.profile", "casadi")) == []


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """set 2 under MOTORS['set2']: time_optimal, elastic_optimal (50 intervals), the thesis law."""
    root = tmp_path_factory.mktemp("elastic") / "artefacts"
    motors = reproduce._motors(reproduce.MOTORS["set2"])
    lame = reproduce.PATHS["lame"]
    runs = [reproduce.Run("simulate", "set2.yaml", lame + [motors, "profile.law=time_optimal"], folder="elastic"),
            reproduce.Run("simulate", "set2.yaml", lame + [motors, "profile.law=elastic_optimal",
                                                           "profile.ocp_intervals=50"], folder="elastic"),
            reproduce.Run("simulate", "set2.yaml", lame + reproduce.LAWS["poly7"])]
    paths = [reproduce.execute(r, CASES, root) for r in runs]
    return root, paths


def _table(text: str) -> list[list[str]]:
    sec = text.split(f"## {TITLE}", 1)[1]
    lines = [ln for ln in sec.splitlines() if ln.startswith("| ")]
    assert lines[0] == "| " + " | ".join(HEADER) + " |"
    return [[c.strip() for c in ln.strip("|").split("|")] for ln in lines[1:]]


@pytest.mark.slow
def test_section_renders_the_artefacts_numbers(folder, tmp_path):
    root, (to_path, eo_path, ref_path) = folder
    assert to_path.parent.parent.name == "elastic" and ref_path.parent.parent == root
    # the report is built in a fresh process that must not load the dynamics
    code = ("from pathlib import Path; from adeptsim.report.build import write_report; "
            f"write_report([Path({str(root)!r})], Path({str(tmp_path)!r}), figures=False)")
    assert modules_loaded(code, ("adeptsim.dynamics", "adeptsim.stages", "adeptsim.profile", "casadi")) == []
    text = (tmp_path / "REPORT.md").read_text()
    assert "set 2 (6 kg, t_f = 0.43 s)" in text and "Motors: 62.5 / 62.5 N m, 30 / 30 rad/s" in text
    rows = _table(text)
    assert [r[0] for r in rows] == ["time_optimal: TOPP-RA on the rigid model",
                                    "elastic_optimal: optimal control on the elastic model (50 intervals)",
                                    "7th-degree polynomial (thesis)"]
    lim = 62.5
    for cells, path in zip(rows, (to_path, eo_path, ref_path)):
        art = read_artifact(path)
        j = art.json
        assert cells[1] == f"{j['cycle_time_s']:.4f}"
        st = j["settling_time_s"]
        window = art.attrs["hold_time_s"]
        if st is None:
            assert cells[2] == "not settled" and cells[3] == f"not settled in the {window:.3g} s window"
        else:
            assert cells[2] == f"{st:.4f}" and cells[3] == f"{j['cycle_time_s'] + st:.4f}"
        tl, tr = j["max_torque_nm"]
        assert cells[4] == f"{tl:.2f} / {tr:.2f}"
        ratio = max(tl, tr) / lim
        assert cells[5].split()[0] == f"{ratio:.3f}" and cells[5].endswith("(over)") == (ratio > 1.0)
        assert cells[6] == f"{j['residual_vibration_m'] * 1e6:.3g}"
        assert cells[7] == f"{j.get('path_deviation_m', 0.0) * 1e3:.3f}"
    # undamped: the rigid law rings on, the elastic one is inside the band at t_f
    assert rows[0][3].startswith("not settled in the") and rows[2][3].startswith("not settled in the")
    eo = read_artifact(eo_path).json
    assert eo["settling_time_s"] == 0.0 and rows[1][3] == rows[1][1]
    # the gap to the rigid bound, read from the profile artefact the simulation names as upstream
    prof = read_artifact(eo_path.parent / "profile.h5")
    assert prof.identity == read_artifact(eo_path).upstream["profile"]
    rb, tf = prof.json["rigid_bound_s"], eo["cycle_time_s"]
    assert math.isclose(rb, read_artifact(to_path).json["cycle_time_s"], rel_tol=1e-9)  # the same TOPP-RA law
    sentence = next(ln for ln in text.splitlines() if ln.startswith("On set 2, elastic_optimal"))
    assert f"t_f = {tf:.4f} s, {1e3 * (tf - rb):.1f} ms ({100 * (tf - rb) / rb:.1f} %) above the rigid bound " \
           f"{rb:.4f} s" in sentence
    assert "62.18 N m, rounded up to 0.5 N m" in text  # the limit is the thesis law's peak torque
    # the CSV carries the same values at full precision
    with open(tmp_path / "tables" / CSV_NAME, newline="") as fh:
        got = list(csv.DictReader(fh))
    assert [r["kind"] for r in got] == ["time_optimal", "elastic", "reference"]
    for r, path in zip(got, (to_path, eo_path, ref_path)):
        j = read_artifact(path).json
        assert float(r["cycle_time_s"]) == j["cycle_time_s"]
        assert [float(r["max_torque_left_nm"]), float(r["max_torque_right_nm"])] == j["max_torque_nm"]
        assert float(r["residual_vibration_m"]) == j["residual_vibration_m"]
        assert (r["settling_time_s"] == "") == (j["settling_time_s"] is None)
    assert float(got[1]["rigid_bound_s"]) == rb


@pytest.mark.slow
def test_no_section_without_motor_limited_runs(folder, tmp_path):
    from adeptsim.report.build import write_report

    _, (_, _, ref_path) = folder
    write_report([ref_path], tmp_path, figures=False)
    text = (tmp_path / "REPORT.md").read_text()
    assert TITLE not in text and not (tmp_path / "tables" / CSV_NAME).exists()
    assert not re.search(r"elastic_optimal", text)


def test_reproduce_studies_are_the_sets_problems_with_the_blend_searched():
    from adeptsim.spec import load_case

    studies = reproduce.elastic_studies()
    assert [s.set for s in studies] == ["set1", "set2", "set3"]
    for st in studies:
        assert st.folder == f"{reproduce.ELASTIC_FOLDER}/optimize-{st.set}" and st.best_folder == reproduce.ELASTIC_FOLDER
        case = load_case(CASES / st.case, st.overrides)
        base = load_case(CASES / st.case, reproduce.PATHS["lame"] + [reproduce._motors(reproduce.MOTORS[st.set]),
                                                                     "profile.law=elastic_optimal"])
        # the start trial is run (d) of elastic_runs: the same robot, path, law and simulation settings
        for sec in ("robot", "path", "profile", "simulation", "payload", "sampling"):
            assert getattr(case, sec) == getattr(base, sec), sec
        opt = case.optimize
        assert case.name == f"{st.set}-optimize" and opt.trials == reproduce.STUDY_TRIALS and opt.seed == 0
        assert opt.objectives == ["total_time"]
        assert opt.constraints.max_torque_nm == max(reproduce.MOTORS[st.set]["max_torque"]) and opt.constraints.settled
        assert opt.space["path.blend.type"] == ["lame", "clothoid"] and opt.space["profile.law"] == ["elastic_optimal"]
        assert opt.space["path.blend.d"] == {"low": 0.015, "high": 0.025}
        assert opt.space["path.blend.e"] == {"low": 0.015, "high": 0.175}
    small = reproduce.elastic_studies(("set2",), trials=2, ocp_intervals=50)
    assert len(small) == 1 and load_case(CASES / "set2.yaml", small[0].overrides).profile.ocp_intervals == 50


@pytest.mark.slow
def test_optimize_best_row(folder, tmp_path):
    """2 trials at 50 intervals on set 2: the row shows its simulate artefact's numbers and is
    never slower than the elastic_optimal row (the study's first trial is that row)."""
    from adeptsim.report.build import write_report

    import shutil

    src, (_, eo_path, _) = folder
    root = tmp_path / "artefacts"  # a copy: the module's folder stays as the other tests expect it
    shutil.copytree(src, root)
    eo_path = root / eo_path.relative_to(src)
    st = reproduce.elastic_studies(("set2",), trials=2, ocp_intervals=50)[0]
    best_path = reproduce.execute_study(st, CASES, root)
    assert best_path.parent == root / "elastic" / "set2-optimize-best"
    assert (root / st.folder / "optimize.h5").exists() and (root / st.folder / "best.yaml").exists()
    write_report([root], tmp_path / "report", figures=False)
    text = (tmp_path / "report" / "REPORT.md").read_text()
    rows = _table(text)
    labels = [r[0] for r in rows]
    assert labels[:2] == ["time_optimal: TOPP-RA on the rigid model",
                          "elastic_optimal: optimal control on the elastic model (50 intervals)"]
    assert labels[2].startswith("optimize's best (2 trials, blend searched, elastic_optimal)")
    assert labels[3] == "7th-degree polynomial (thesis)"
    cells, j = rows[2], read_artifact(best_path).json
    assert cells[1] == f"{j['cycle_time_s']:.4f}"
    assert j["settling_time_s"] is not None and cells[3] == f"{j['cycle_time_s'] + j['settling_time_s']:.4f}"
    tl, tr = j["max_torque_nm"]
    assert cells[4] == f"{tl:.2f} / {tr:.2f}" and max(tl, tr) <= 62.5 * (1 + 1e-3)
    eo = read_artifact(eo_path).json
    assert j["cycle_time_s"] + j["settling_time_s"] <= eo["cycle_time_s"] + eo["settling_time_s"] + 1e-9
    with open(tmp_path / "report" / "tables" / CSV_NAME, newline="") as fh:
        got = {r["kind"]: r for r in csv.DictReader(fh)}
    assert float(got["optimized"]["cycle_time_s"]) == j["cycle_time_s"]
    assert float(got["optimized"]["total_time_s"]) <= float(got["elastic"]["total_time_s"])
