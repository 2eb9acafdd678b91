"""CI reproduction of the thesis (issue 6, point 5; issue 5's qualitative findings).

One ``adeptsim reproduce --no-figures`` run of every case of chapters 2-4 per test session
(the fixture ``thesis`` of conftest.py; tests/test_engine_regression.py and
tests/test_thesis_elastic_runs.py read the same run) serves this module.  The reproducible
tables are regenerated and their cells checked here against the thesis values within the
stated tolerances, the deviations recomputed from the CSV's two numbers (not read from the
report's own verdict); every other table must state a verdict, in REPORT.md and in the
summary the command prints.  The thesis's qualitative findings of chapter 4 are checked on
the simulation artefacts of the same run.
"""

from __future__ import annotations

import csv
import json
import re
from collections import defaultdict
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

from adeptsim.model import modal
from adeptsim.spec import Case

# the session's one reproduction (conftest.py): its readers run on one xdist worker (make test: --dist loadgroup)
pytestmark = pytest.mark.xdist_group("thesis_reproduction")

TABLES = ["2.3", "2.5", "2.6", "3.1", "3.4", "3.5"] + [f"4.{k}" for k in range(2, 14)]


def _rows(out: Path, tid: str) -> list[dict]:
    with open(out / "tables" / f"table_{tid.replace('.', '_')}.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert rows, tid
    for r in rows:
        r["ours"], r["thesis"] = float(r["ours"]), float(r["thesis"])
    return rows


def _dev(r) -> float:
    return abs(r["ours"] / r["thesis"] - 1.0)


def test_table_2_3_frequencies_within_0_1_percent(thesis):
    rows = _rows(thesis, "2.3")
    assert len(rows) == 18
    assert max(_dev(r) for r in rows) < 1e-3


@pytest.mark.parametrize("tid", ["2.5", "2.6"])
def test_tables_2_5_2_6_static_deflections_within_0_2_percent(thesis, tid):
    rows = _rows(thesis, tid)
    assert len(rows) == 12
    for r in rows:                                   # um; 0.01 um near zero
        assert abs(r["ours"] - r["thesis"]) <= max(2e-3 * abs(r["thesis"]), 0.01), r


def test_table_3_1_blend_lengths(thesis):
    rows = {r["row"].split(" (")[0]: r for r in _rows(thesis, "3.1")}
    for name in ("Lamé", "polar", "extended Lamé"):
        assert abs(rows[name]["ours"] - rows[name]["thesis"]) < 0.01, rows[name]
    # the symmetric clothoid of exact Fresnel integrals is not the printed 41.333 mm (docs/thesis_account.md);
    # closed form 41.998 mm = sqrt(2) x 25 mm / (C + S) at pi/4 (eq. 3.4, tests/test_path.py)
    assert abs(rows["clothoid"]["ours"] - 41.998) < 0.01


def test_table_3_4_peak_speeds_and_accelerations(thesis):
    rows = _rows(thesis, "3.4")
    assert len(rows) == 24
    for r in rows:
        if r["column"] == "clothoid":
            continue
        tol = 0.015 if (r["column"], r["row"]) == ("polar", "1/8 trapezoid") else 0.005
        assert _dev(r) < tol, r


@pytest.mark.parametrize("tid", ["4.3", "4.7"])
def test_peak_speeds_of_the_simulated_motion(thesis, tid):
    rows = [r for r in _rows(thesis, tid) if r["quantity"] == "peak speed"]
    assert len(rows) == 12
    smooth = [r for r in rows if r["row"] in ("7th-degree polynomial", "bang-bang")]
    assert len(smooth) == 6
    assert max(_dev(r) for r in smooth) < 0.01
    if tid == "4.3":
        assert sum(_dev(r) < 0.005 for r in smooth) == 6
    # trapezoids: above the thesis's, never below (the vibration velocity adds; see the report)
    assert all(r["ours"] > r["thesis"] for r in rows if r not in smooth)


def _printed_verdicts(out: Path) -> dict[str, str]:
    """The table lines ``adeptsim reproduce`` printed (``  Table 2.3: reproduced``)."""
    text = (out / "stdout.txt").read_text()
    found = dict(re.findall(r"^  Table (\d+\.\d+): (.+)$", text, re.M))
    assert re.search(r"^wrote .*REPORT\.md$", text, re.M), text
    return found


def test_every_table_states_a_verdict(thesis):
    text = (thesis / "REPORT.md").read_text()
    printed = _printed_verdicts(thesis)
    assert set(TABLES) <= set(printed), sorted(set(TABLES) - set(printed))
    assert "Not computed" not in text
    for tid in TABLES:
        m = re.search(rf"^### Table {re.escape(tid)}:.*?\n\n\*\*Verdict: ([A-Z ]+)\.\*\* (.+)$", text, re.M)
        assert m, f"Table {tid} has no verdict"
        assert m.group(1) in ("REPRODUCED", "PARTLY REPRODUCED", "DIFFERS", "QUALITATIVE"), m.group(1)
        assert "not computed" not in m.group(2), (tid, m.group(2))
        assert re.search(rf"^\| {re.escape(tid)} \|", text, re.M), f"Table {tid} missing from the summary"
        # the command's summary line and the report's verdict are the same status
        assert printed[tid].upper() == m.group(1), (tid, printed[tid], m.group(1))


# ----------------------------------------------------------------------------- chapter 4 findings
def _simulations(out: Path) -> dict[str, list[dict]]:
    runs = defaultdict(list)
    for fn in sorted((out / "artefacts").glob("*/simulate.h5")):
        with h5py.File(fn, "r") as f:
            case = yaml.safe_load(f.attrs["case_yaml"])
            m = json.loads(f.attrs["json"])
            spec = (np.asarray(f["spectrum/f"]), np.asarray(f["spectrum/psd_q_e"]))
        p = case["profile"]
        law = p["law"] + (f"_{round(1 / p['accel_fraction'])}" if p["law"] == "trapezoid" else "")
        runs[case["name"].split("-")[0]].append({"case": case, "m": m, "law": law,
                                                  "path": case["path"]["blend"]["type"], "spec": spec})
    return runs


@pytest.fixture(scope="module")
def sims(thesis):
    runs = _simulations(thesis)
    assert sorted(runs) == ["set1", "set2", "set3", "set4"]
    # set 4 adds the two extended blends; its other two columns are set 2's runs (Table 4.12)
    assert {k: len(v) for k, v in runs.items()} == {"set1": 12, "set2": 12, "set3": 12, "set4": 8}
    return runs


def test_peak_deflection_rises_with_peak_torque(sims):
    for name, runs in sims.items():
        torque = [max(r["m"]["max_torque_nm"]) for r in runs]
        defl = [r["m"]["max_deflection_m"] for r in runs]
        from scipy import stats  # here: its import costs every collecting worker seconds

        rho = stats.spearmanr(torque, defl).statistic
        assert rho > 0.9, (name, rho)


def test_set1_polynomial_has_a_lower_rms_error_than_the_eighth_trapezoid_on_every_path(sims):
    by = {(r["path"], r["law"]): r["m"]["rms_accel_error_m_s2"] for r in sims["set1"]}
    paths = {p for p, _ in by}
    assert len(paths) == 3
    for p in paths:
        assert by[(p, "poly7")] < by[(p, "trapezoid_8")], p


def test_elastic_spectrum_is_dominated_by_the_first_two_modes(sims):
    for name, runs in sims.items():
        for r in runs:
            case = Case.model_validate(r["case"])
            f_modes = modal.frequencies(case.robot.to_core(), np.array(case.path.pick), payload=case.payload)[:3]
            f, P = r["spec"]

            def band(fc):
                sel = (f >= 0.85 * fc) & (f <= 1.15 * fc)
                return float(np.trapezoid(P[sel], f[sel]))

            e1, e2, e3 = (band(fc) for fc in f_modes)
            assert e3 < 0.01 * min(e1, e2), (name, r["path"], r["law"], e1, e2, e3)
