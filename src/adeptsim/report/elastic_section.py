"""Report section "Time-optimal on the elastic robot", read from simulate artefacts.

For sets 1-3 (Lamé path, d = e = 25 mm) under motor limits (``robot.motors``), the laws
designed under those limits: ``time_optimal`` (TOPP-RA on the rigid model) alone, with an input
shaper and with a path-jerk limit (``profile.max_jerk``), and ``elastic_optimal`` (optimal
control on the elastic model); the thesis's 7th-degree law at the set's own t_f is the
reference.  With ``adeptsim reproduce --studies``, one more row: the best design of a small
``adeptsim optimize`` study of the same problem (blend searched, elastic_optimal), read from the
simulate artefact of its ``best.yaml`` (case ``<set>-optimize-best``; the number of trials from
the study's ``optimize.h5`` when it is among the inputs).  Every number comes from the artefacts (``adeptsim reproduce`` runs the cases, see
:func:`adeptsim.study.reproduce.elastic_runs`); the rigid bound of ``elastic_optimal`` is read
from the profile artefact its simulate artefact names as upstream.  Nothing here simulates.
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from .index import Entry, Index, sim_settings
from .render import cell, write_atomic
from .tables.simulation import SET_TITLES

__all__ = ["TITLE", "CSV_NAME", "SETS", "Row", "collect", "elastic_section", "row_cells"]

TITLE = "Time-optimal on the elastic robot"
CSV_NAME = "time_optimal_elastic.csv"
SETS = ("set1", "set2", "set3")
PATH = "lame"
#: the order of the rows in a set's table
KINDS = ("time_optimal", "shaped", "jerk", "elastic", "optimized", "reference")
#: case names of an optimize study of a set and of its best design's simulation (study/reproduce.py)
STUDY_SUFFIX, BEST_SUFFIX = "-optimize", "-optimize-best"


@dataclass
class Row:
    set: str
    kind: str
    label: str
    entry: Entry
    limit: list[float] | None            # the motors' max_torque [N m] the row is judged against
    rigid_bound_s: float | None = None   # elastic_optimal: TOPP-RA's rigid cycle time, from its profile

    @property
    def json(self) -> dict:
        return self.entry.art.json

    @property
    def window_s(self) -> float:
        """The hold after t_f in which the settling time is looked for [s]."""
        v = self.entry.art.attrs.get("hold_time_s")
        return float(v) if v is not None else float(self.entry.case["simulation"]["hold_time"])

    @property
    def total_s(self) -> float | None:
        """t_f + settling time; None when the motion does not settle within the window."""
        st = self.json.get("settling_time_s")
        return None if st is None else float(self.json["cycle_time_s"]) + float(st)

    @property
    def limit_ratio(self) -> float | None:
        if self.limit is None:
            return None
        return max(abs(float(t)) / float(lim) for t, lim in zip(self.json["max_torque_nm"], self.limit))


def _kind(e: Entry) -> str | None:
    p = e.case["profile"]
    if any(e.case.get("name") == f"{s}{BEST_SUFFIX}" for s in SETS):
        return "optimized"
    shaper, jerk = p.get("shaper"), p.get("max_jerk")
    if e.law == "time_optimal":
        return {(False, False): "time_optimal", (True, False): "shaped", (False, True): "jerk"}.get(
            (shaper is not None, jerk is not None))
    if e.law == "elastic_optimal" and shaper is None and p.get("objective") in (None, "time"):
        return "elastic"
    if e.law == "poly7" and shaper is None:
        return "reference"
    return None


def _motors(e: Entry) -> dict | None:
    return e.case["robot"].get("motors")


def _blend_note(e: Entry) -> str:
    b = e.case["path"]["blend"]
    return f"{b['type']}, d = {float(b['d']) * 1e3:.1f} mm, e = {float(b['e']) * 1e3:.1f} mm"


def _label(kind: str, e: Entry, profile_json: dict, n_trials: int | None = None) -> str:
    p = e.case["profile"]
    if kind == "optimized":
        n = f"{n_trials} trials, " if n_trials else ""
        return f"optimize's best ({n}blend searched, {p['law']}): {_blend_note(e)}"
    if kind == "time_optimal":
        return "time_optimal: TOPP-RA on the rigid model"
    if kind == "shaped":
        sh = p["shaper"]
        modes = ", ".join(str(m) for m in sh.get("modes", ()))
        return f"time_optimal + {str(sh['type']).upper()} shaper (modes {modes}, {sh.get('space', 'task')} space)"
    if kind == "jerk":
        return f"time_optimal, path jerk at most {float(p['max_jerk']):g} m/s^3"
    if kind == "elastic":
        n = profile_json.get("ocp_intervals") or p.get("ocp_intervals")
        return "elastic_optimal: optimal control on the elastic model" + (f" ({n} intervals)" if n else "")
    return "7th-degree polynomial (thesis)"


def collect(idx: Index) -> dict[tuple, list[Row]]:
    """(set, motors, simulation settings) -> the rows of one table, in :data:`KINDS` order.

    A table is made for each motor limit given to a time_optimal or elastic_optimal run of the
    set; the reference (the set's 7th-degree law, with or without motors in its case) joins every
    table of the same simulation settings and is judged against that table's limit."""
    profiles = {e.art.identity: e for e in idx.by_stage("profile")}
    out: dict[tuple, list[Row]] = {}
    for s in SETS:
        best = [e for e in idx.by_stage("simulate") if e.case.get("name") == f"{s}{BEST_SUFFIX}"]
        unique = {e.art.identity: e for e in idx.find("simulate", study=s, path=PATH)  # one row per identity
                  if not any(e is b for b in best)}  # (the best may share the identity of the elastic row)
        # optimize's best: any path (the study searches the blend), recognised by its case name
        unique.update({e.art.identity + BEST_SUFFIX: e for e in best})
        trials = {(json.dumps(_motors(e), sort_keys=True), sim_settings(e)): e.art.json.get("n_trials")
                  for e in idx.by_stage("optimize") if e.case.get("name") == f"{s}{STUDY_SUFFIX}"}
        entries = [(k, e) for e in unique.values() if (k := _kind(e)) is not None]
        keys = dict.fromkeys((json.dumps(_motors(e), sort_keys=True), sim_settings(e))
                             for k, e in entries if k != "reference" and _motors(e) is not None)
        for key in keys:
            motors = json.loads(key[0])
            rows = []
            for k, e in entries:
                if sim_settings(e) != key[1]:
                    continue
                if k != "reference" and json.dumps(_motors(e), sort_keys=True) != key[0]:
                    continue
                prof = profiles.get(e.art.upstream.get("profile", ""))
                pj = {} if prof is None else prof.art.json
                row = Row(s, k, _label(k, e, pj, trials.get(key)), e, [float(x) for x in motors["max_torque"]])
                if k == "elastic" and pj.get("rigid_bound_s") is not None:
                    row.rigid_bound_s = float(pj["rigid_bound_s"])
                rows.append(row)
            rows.sort(key=lambda r: KINDS.index(r.kind))  # stable: artefact order within a kind
            out[(s, *key)] = rows
    return out


def row_cells(r: Row) -> list[str]:
    """The Markdown cells of one row (the numbers the tests compare with the artefact's JSON)."""
    j = r.json
    st = j.get("settling_time_s")
    tl, tr = j["max_torque_nm"]
    ratio = r.limit_ratio
    return [r.label,
            cell(j["cycle_time_s"], "{:.4f}"),
            "not settled" if st is None else cell(st, "{:.4f}"),
            f"not settled in the {r.window_s:.3g} s window" if r.total_s is None else cell(r.total_s, "{:.4f}"),
            f"{tl:.2f} / {tr:.2f}",
            "–" if ratio is None else f"{ratio:.3f}" + (" (over)" if ratio > 1.0 + 1e-9 else ""),
            cell(j.get("residual_vibration_m"), "{:.3g}", 1e6),
            cell(j.get("path_deviation_m", 0.0), "{:.3f}", 1e3)]


HEADER = ["trajectory", "t_f [s]", "settling after t_f [s]", "total time [s]", "peak elastic torque L / R [N m]",
          "peak / limit", "residual vibration [um]", "path deviation [mm]"]


def _gap_sentence(s: str, rows: list[Row]) -> str:
    el = [r for r in rows if r.kind == "elastic"]
    if not el:
        return f"No elastic_optimal run of {s} among the artefacts."
    parts = []
    for r in el:
        tf, rb = float(r.json["cycle_time_s"]), r.rigid_bound_s
        if rb is None:
            parts.append(f"elastic_optimal ends at t_f = {tf:.4f} s; its rigid bound is not among the artefacts "
                         "(the profile artefact its simulation names as upstream)")
            continue
        gap = tf - rb
        parts.append(f"elastic_optimal ends at t_f = {tf:.4f} s, {1e3 * gap:.1f} ms ({100 * gap / rb:.1f} %) "
                     f"{'above' if gap >= 0 else 'below'} the rigid bound {rb:.4f} s (TOPP-RA on the rigid model "
                     f"under the same limits), at {r.limit_ratio:.3f} of the limit on the elastic model")
    to = [r for r in rows if r.kind == "time_optimal"]
    tail = (f"; the rigid time-optimal law itself needs {to[-1].limit_ratio:.2f} times the limit there"
            if to and to[-1].limit_ratio is not None else "")
    return "On " + s.replace("set", "set ") + ", " + "; ".join(parts) + tail + "."


def _limit_note(rows: list[Row]) -> str:
    ref = [r for r in rows if r.kind == "reference"]
    lim = rows[0].limit
    if not ref or lim is None:
        return ""
    peak = max(float(t) for t in ref[-1].json["max_torque_nm"])
    if all(math.isclose(x, math.ceil(2.0 * peak - 1e-9) / 2.0) for x in lim):
        return (f" The limit is the torque the thesis's trajectory needs: the 7th-degree law's peak elastic torque "
                f"on this set, {peak:.2f} N m, rounded up to 0.5 N m.")
    return ""


def _csv(tables: dict[tuple, list[Row]]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["set", "kind", "trajectory", "cycle_time_s", "settling_time_s", "total_time_s", "window_s",
                "max_torque_left_nm", "max_torque_right_nm", "limit_left_nm", "limit_right_nm", "torque_limit_ratio",
                "residual_vibration_m", "path_deviation_m", "rigid_bound_s", "artefact"])
    for rows in tables.values():
        for r in rows:
            j = r.json
            w.writerow([r.set, r.kind, r.label, repr(float(j["cycle_time_s"])),
                        "" if j.get("settling_time_s") is None else repr(float(j["settling_time_s"])),
                        "" if r.total_s is None else repr(r.total_s), repr(r.window_s),
                        *(repr(float(t)) for t in j["max_torque_nm"]),
                        *(("", "") if r.limit is None else (repr(x) for x in r.limit)),
                        "" if r.limit_ratio is None else repr(r.limit_ratio),
                        repr(float(j["residual_vibration_m"])), repr(float(j.get("path_deviation_m", 0.0))),
                        "" if r.rigid_bound_s is None else repr(r.rigid_bound_s),
                        "" if r.entry.art.path is None else str(r.entry.art.path)])
    return buf.getvalue()


def elastic_section(idx: Index, out_dir: Path, *, log: Callable[[str], None] | None = None) -> list[str]:
    """The section's Markdown lines (empty without motor-limited time_optimal / elastic_optimal
    simulate artefacts of sets 1-3 in the index); writes ``out_dir/tables/time_optimal_elastic.csv``."""
    tables = collect(idx)
    if not tables:
        return []
    lines = [f"## {TITLE}", "",
             "Under each set's motor limits (`robot.motors`), the shortest motions along the set's Lamé path "
             "(d = e = 25 mm): `time_optimal`, the time-optimal path motion of the rigid model (TOPP-RA), alone, "
             "with an input shaper and with a bounded path jerk; and `elastic_optimal`, an optimal control problem "
             "on the elastic model (CasADi/IPOPT) whose result is checked on the full elastic simulation; the "
             "thesis's 7th-degree law at the set's own t_f is the reference. Every row is the full elastic "
             "simulation of its law. A law designed on the rigid model meets the limit on the rigid model; the "
             "peak torque here is the elastic model's. Settling time: after t_f, until |X - X_static| stays in "
             "the band; total time = t_f + settling. The sets are undamped: a motion that leaves the robot "
             "vibrating above the band never settles.", ""]
    for (s, motors, (window, zeta, band)), rows in tables.items():
        m = json.loads(motors)
        tl, tr = m["max_torque"]
        speeds = m.get("max_speed")
        lines += [f"### {SET_TITLES.get(s, s)}", "",
                  f"Motors: {tl:g} / {tr:g} N m" + (f", {speeds[0]:g} / {speeds[1]:g} rad/s" if speeds else "")
                  + f". Damping ratio {zeta:g}, settling band {band * 1e6:g} um, {window:g} s hold after t_f."
                  + _limit_note(rows), "",
                  "| " + " | ".join(HEADER) + " |", "|---" * len(HEADER) + "|"]
        lines += ["| " + " | ".join(row_cells(r)) + " |" for r in rows]
        lines += ["", _gap_sentence(s, rows), ""]
    write_atomic(Path(out_dir) / "tables" / CSV_NAME, _csv(tables))
    lines += [f"The rows at full precision: `tables/{CSV_NAME}`.", ""]
    if log:
        log(f"report: section '{TITLE}' from {sum(len(r) for r in tables.values())} simulate artefacts")
    return lines
