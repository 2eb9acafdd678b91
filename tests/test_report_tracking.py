"""Report section "Closed-loop tracking" (adeptsim.report.tracking_section).

A small instance of what ``adeptsim reproduce`` runs for it (set 2, the 30 Hz PD with the rigid
and the elastic feedforward, without and with the ZVD shaper), plus one loop that diverges (a
0.01 kg m^2 rotor at 100 Hz, measured to diverge at 20 kHz on set 2) and the chapter-4 run of
the same case, through the reproduce runner into one folder.  The section's table is checked
against the artefacts' JSON, its absence without track artefacts, and the chapter-4 tables
against those of the chapter-4 run alone: the track runs' upstream artefacts (their case has a
``control`` section) must not enter them.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest

from adeptsim.artifacts import case_data, read_artifact
from adeptsim.report.build import build_tables, write_report
from adeptsim.report.index import build_index
from adeptsim.report.render import table_csv
from adeptsim.report.tracking_section import CSV_NAME, HEADER, TITLE
from adeptsim.study import reproduce
from conftest import modules_loaded

CASES = Path(__file__).resolve().parents[1] / "cases" / "thesis"
pytestmark = pytest.mark.xdist_group("test_report_tracking")


def test_reproduce_runs_the_section_for_sets_1_to_3():
    runs = reproduce.tracking_runs()
    n = len(reproduce.TRACKING_BANDWIDTHS) * len(reproduce.TRACKING_FEEDFORWARD) * len(reproduce.TRACKING_SHAPERS)
    assert n == 12
    assert [r.case for r in runs] == [f"set{k}.yaml" for k in (1, 2, 3) for _ in range(n)]
    assert all(r.stage == "track" and r.folder == reproduce.TRACKING_FOLDER for r in runs)
    for r in runs:
        assert set(reproduce.PATHS["lame"] + reproduce.LAWS["poly7"]) <= set(r.overrides)
        control = [o for o in r.overrides if o.startswith("control=")]
        assert len(control) == 1 and "rotor_inertia: [1, 1]" in control[0] and "servo_rate_hz" not in control[0]
    assert sum(reproduce.SHAPER in r.overrides for r in runs) == len(runs) // 2
    labels = [r.label for r in reproduce.thesis_runs()]
    assert all(r.label in labels for r in runs)
    assert len(labels) == len(set(labels))


def test_section_module_does_not_import_the_dynamics():
    assert modules_loaded("import adeptsim.report.tracking_section, adeptsim.report.build",
                          ("adeptsim.dynamics", "adeptsim.control", "adeptsim.stages", "adeptsim.model",
                           "control")) == []


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """root/set2: the chapter-4 run; root/tracking: 4 track runs of set 2 at 30 Hz and a diverging one."""
    root = tmp_path_factory.mktemp("tracking") / "artefacts"
    thesis = reproduce.execute(reproduce.Run("simulate", "set2.yaml", reproduce.PATHS["lame"] + reproduce.LAWS["poly7"]),
                               CASES, root)
    runs = reproduce.tracking_runs(sets=("set2",), bandwidths=(30.0,))
    diverging = reproduce.tracking_runs(sets=("set2",), bandwidths=(100.0,), feedforward=("rigid",),
                                        shapers=(("none", None),), rotor_inertia=0.01)
    tracks = [reproduce.execute(r, CASES, root) for r in runs + diverging]
    return root, thesis, tracks


def _section(text: str) -> str:
    return text.split(f"## {TITLE}", 1)[1].split("\n## ", 1)[0]


def _tables(sec: str) -> list[list[list[str]]]:
    """Each Markdown table of the section as rows of cells (header checked, then dropped)."""
    out, cur = [], None
    for ln in sec.splitlines():
        if ln.startswith("| "):
            if cur is None:
                assert ln == "| " + " | ".join(HEADER) + " |"
                cur = []
                out.append(cur)
            elif not ln.startswith("|---"):
                cur.append([c.strip() for c in ln.strip().strip("|").split("|")])
        elif not ln.startswith("|"):
            cur = None
    return out


def _close(cell: str, value: float, scale: float = 1.0) -> bool:
    """A cell printed with 3 significant digits (or 1 decimal) equals ``value * scale``."""
    return math.isclose(float(cell), value * scale, rel_tol=5e-3, abs_tol=0.051 if "." in cell and
                        len(cell.split(".")[1]) == 1 else 0.0)


def test_section_renders_the_artefacts_numbers(folder, tmp_path):
    root, _, tracks = folder
    write_report([root], tmp_path, figures=False)
    sec = _section((tmp_path / "REPORT.md").read_text())
    tables = _tables(sec)
    assert sorted(map(len, tables)) == [1, 4]  # the 1 kg m^2 loop and the 0.01 kg m^2 one
    tables.sort(key=len, reverse=True)
    rows = {(r[0], r[1], r[2]): r for t in tables for r in t}
    assert len(rows) == 5
    zvd = "zvd (modes 1, 2, task)"
    assert [(r[1], r[2]) for r in tables[0]] == [("rigid", "none"), ("elastic", "none"), ("rigid", zvd), ("elastic", zvd)]
    with open(tmp_path / "tables" / CSV_NAME, newline="") as fh:
        csv_rows = {row["artefact"]: row for row in csv.DictReader(fh)}
    assert len(csv_rows) == 5
    for p in tracks:
        a = read_artifact(p)
        j = a.json
        sh = case_data(a.case_yaml)["profile"]["shaper"]
        shaper = "none" if sh is None else f"{sh['type']} (modes {', '.join(map(str, sh['modes']))}, {sh['space']})"
        r = rows[(f"{j['bandwidth_hz']:g}", j["feedforward"], shaper)]
        for cell, key in ((r[3], "max_tracking_error_rad"), (r[4], "rms_tracking_error_rad")):
            left, right = cell.split(" / ")
            assert _close(left, j[key][0], 1e6) and _close(right, j[key][1], 1e6)
        left, right = r[9].split(" / ")
        assert _close(left, j["max_torque_nm"][0]) and _close(right, j["max_torque_nm"][1])
        assert _close(r[6], j["perfect_residual_vibration_m"], 1e6)
        assert r[8] == ("not settled" if j["perfect_settling_time_s"] is None else f"{j['perfect_settling_time_s']:.4f}")
        d = j["predicted_spectral_radius"] - 1.0
        assert r[11] == (f"1 + {d:.2g}" if d >= 0 else f"1 - {-d:.2g}")
        if j["stable"]:
            assert r[10] == "yes"
            assert _close(r[5], j["residual_vibration_m"], 1e6)
            assert r[7] == ("not settled" if j["settling_time_s"] is None else f"{j['settling_time_s']:.4f}")
        else:
            assert r[10] == f"diverged at {j['diverged_at_s']:.4g} s" and r[5] == "–" and r[7] == "diverged"
        c = next(v for k, v in csv_rows.items() if Path(k).resolve() == Path(p).resolve())
        assert float(c["max_tracking_error_left_rad"]) == j["max_tracking_error_rad"][0]
        assert float(c["perfect_residual_vibration_m"]) == j["perfect_residual_vibration_m"]
        assert c["stable"] == str(j["stable"]).lower()
    # the 1 kg m^2 loop is stable, the 0.01 kg m^2 one at 100 Hz diverges (docs/control.md)
    assert [r[10] for r in tables[0]] == ["yes"] * 4
    assert tables[1][0][10].startswith("diverged at")
    assert "rotor of 1 kg m^2" in sec and "rotor of 0.01 kg m^2" in sec and "servo 20000 Hz (the sampling rate)" in sec
    assert "Over the 5 runs, 4 are stable." in sec


def test_section_absent_without_track_artefacts(folder, tmp_path):
    root, thesis, _ = folder
    write_report([thesis.parent], tmp_path, figures=False)
    text = (tmp_path / "REPORT.md").read_text()
    assert f"## {TITLE}" not in text
    assert not (tmp_path / "tables" / CSV_NAME).exists()


def test_track_runs_leave_the_chapter_4_tables_unchanged(folder):
    """The track runs' folders show their upstream simulate (the chapter-4 run's identity for
    the unshaped ones, a shaped poly7 for the others) stamped with their case: none of them may
    enter a thesis study, so every chapter-4 table is the one of the chapter-4 run alone."""
    root, thesis, _ = folder
    idx = build_index([root])
    sims = idx.by_stage("simulate")
    assert len(sims) == 6  # the chapter-4 run and the 5 track runs' upstream views
    in_set2 = [e for e in sims if "set2" in e.studies]
    assert [Path(e.art.path).resolve() for e in in_set2] == [thesis.resolve()]
    assert all(e.case.get("control") is not None for e in sims if e not in in_set2)
    assert len(idx.find("track", study="set2")) == 5  # the track artefacts themselves are set 2's
    alone = {t.id: table_csv(t) for t in build_tables(build_index([thesis.parent]))}
    both = {t.id: table_csv(t) for t in build_tables(idx)}
    assert both == alone
    assert any("4.8" == k for k in both) and both["4.8"].count("\n") > 2
