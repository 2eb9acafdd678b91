"""Report section "Closed-loop tracking", read from ``track`` artefacts (docs/control.md).

The thesis simulates the robot under a perfect joint controller (``simulate``: the actuated
angles follow the plan exactly, the inverse model eqs. 2.49-2.50 gives the torques).  ``track``
closes a sampled joint loop on the direct model (eq. 2.46) instead: feedforward plus feedback
torques, the joints lag, the end effector vibrates as a result.  ``adeptsim reproduce`` runs,
for sets 1-3 (the thesis's 7th-degree law on the Lamé path), a PD per motor at several
bandwidths with the rigid and the elastic feedforward, without and with the ZVD shaper
(:func:`adeptsim.study.reproduce.tracking_runs`); this module renders one table per set and
loop from the ``track`` artefacts found in the index (any others too: a table per case and
fixed loop parameters), the perfect controller's numbers from the same artefact's JSON (its
upstream ``simulate``).  Nothing here simulates.
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from .index import Entry, Index, PATH_NAMES, PROFILE_NAMES, sim_settings, studies
from .render import cell, write_atomic
from .tables.simulation import SET_TITLES

__all__ = ["TITLE", "CSV_NAME", "HEADER", "Row", "collect", "row_cells", "tracking_section"]

TITLE = "Closed-loop tracking"
CSV_NAME = "closed_loop_tracking.csv"
#: display order of the feedforward kinds (others follow, by name)
FEEDFORWARD_ORDER = ("none", "rigid", "elastic")
#: the loop's parameters that are the same within one table (the rows vary bandwidth, feedforward, shaper)
LOOP_KEYS = ("controller", "damping_ratio_loop", "schedule", "servo_rate_hz", "delay_samples", "counts_per_rev",
             "rotor_inertia_kg_m2", "hold_feedforward", "torque_limit_nm")

HEADER = ["bandwidth [Hz]", "feedforward", "shaper", "max tracking error L / R [urad]",
          "rms tracking error L / R [urad]", "residual vibration [um]", "perfect controller [um]",
          "settling after t_f [s]", "perfect controller [s]", "peak torque L / R [N m]", "stable",
          "spectral radius at the pick pose"]


@dataclass
class Row:
    entry: Entry

    @property
    def json(self) -> dict:
        return self.entry.art.json

    @property
    def bandwidth_hz(self) -> float | None:
        v = self.json.get("bandwidth_hz")
        return None if v is None else float(v)

    @property
    def feedforward(self) -> str:
        return str(self.json.get("feedforward"))

    @property
    def shaper(self) -> str:
        """``none`` or the shaper of the case's profile, e.g. ``zvd (modes 1, 2, task)``."""
        sh = self.entry.case["profile"].get("shaper")
        if not sh:
            return "none"
        modes = ", ".join(str(m) for m in sh.get("modes") or ())
        return f"{sh['type']} (modes {modes}, {sh.get('space', 'task')})"

    @property
    def stable(self) -> bool:
        return bool(self.json.get("stable"))

    @property
    def max_error_rad(self) -> float:
        """The larger of the two motors' max tracking errors [rad]."""
        return max(float(x) for x in self.json["max_tracking_error_rad"])

    @property
    def residual_ratio(self) -> float | None:
        """Residual vibration of the closed loop over the perfect controller's (None: diverged)."""
        r, p = self.json.get("residual_vibration_m"), self.json.get("perfect_residual_vibration_m")
        return None if r is None or not p else float(r) / float(p)

    def sort_key(self) -> tuple:
        ff = self.feedforward
        return (self.shaper != "none", self.shaper,
                math.inf if self.bandwidth_hz is None else self.bandwidth_hz,
                FEEDFORWARD_ORDER.index(ff) if ff in FEEDFORWARD_ORDER else len(FEEDFORWARD_ORDER), ff)


def _table_key(e: Entry) -> str:
    """What one table's rows share: the case (name, path, law without its shaper), the
    simulation settings and the loop's fixed parameters."""
    j = e.art.json
    return json.dumps({"name": e.case.get("name"), "path": e.path, "law": e.law, "sim": sim_settings(e),
                       "loop": {k: j.get(k) for k in LOOP_KEYS}}, sort_keys=True)


def collect(idx: Index) -> dict[str, list[Row]]:
    """Table key -> its rows (ordered: shaper, bandwidth, feedforward), from every ``track``
    artefact of the index (one row per artefact identity)."""
    unique = {e.art.identity: e for e in idx.find("track")}
    out: dict[str, list[Row]] = {}
    for e in unique.values():
        out.setdefault(_table_key(e), []).append(Row(e))
    for rows in out.values():
        rows.sort(key=Row.sort_key)
    return dict(sorted(out.items(), key=lambda kv: (str(kv[1][0].entry.case.get("name")), kv[0])))


def _pair(v, fmt: str, scale: float = 1.0) -> str:
    return " / ".join(cell(x, fmt, scale) for x in v)


def _radius(rho) -> str:
    if rho is None:
        return "–"
    d = float(rho) - 1.0
    return f"1 + {d:.2g}" if d >= 0 else f"1 - {-d:.2g}"


def _settling(j: dict, key: str, stable: bool = True) -> str:
    if not stable:
        return "diverged"
    v = j.get(key)
    return "not settled" if v is None else f"{float(v):.4f}"


def row_cells(r: Row) -> list[str]:
    """The Markdown cells of one row (the numbers the tests compare with the artefact's JSON)."""
    j = r.json
    bw = "explicit gains" if r.bandwidth_hz is None else f"{r.bandwidth_hz:g}"
    stable = "yes" if r.stable else (f"diverged at {float(j['diverged_at_s']):.4g} s"
                                     if j.get("diverged_at_s") is not None else "diverged")
    return [bw, r.feedforward, r.shaper,
            _pair(j["max_tracking_error_rad"], "{:.3g}", 1e6),
            _pair(j["rms_tracking_error_rad"], "{:.3g}", 1e6),
            cell(j.get("residual_vibration_m"), "{:.3g}", 1e6),
            cell(j.get("perfect_residual_vibration_m"), "{:.3g}", 1e6),
            _settling(j, "settling_time_s", r.stable),
            _settling(j, "perfect_settling_time_s"),
            _pair(j["max_torque_nm"], "{:.1f}"),
            stable,
            _radius(j.get("predicted_spectral_radius"))]


def _title(e: Entry) -> str:
    sets = [s for s in studies(e.case, e.art.stage) if s in SET_TITLES]
    head = SET_TITLES[sets[0]] if sets else str(e.case.get("name"))
    law = PROFILE_NAMES.get(e.law, e.law)
    return f"{head}: {law}, {PATH_NAMES.get(e.path, e.path)} path"


def _loop_note(r: Row) -> str:
    """One sentence: the loop's fixed parameters, read from the artefact."""
    j, e = r.json, r.entry
    rotor = j.get("rotor_inertia_kg_m2") or [0.0, 0.0]
    rot = (f"{float(rotor[0]):g} kg m^2" if float(rotor[0]) == float(rotor[1])
           else f"{float(rotor[0]):g} / {float(rotor[1]):g} kg m^2")
    rate = float(j["servo_rate_hz"])
    srate = float(e.case["sampling"]["rate"])
    counts = j.get("counts_per_rev")
    limit = j.get("torque_limit_nm")
    zeta = sim_settings(e)[1]
    parts = [f"{str(j.get('controller')).upper()} per motor, damping ratio {float(j['damping_ratio_loop']):g}, "
             f"gains on the rigid reduced mass at {'the pick pose' if j.get('schedule') == 'pose' else 'every node'} "
             f"plus a rotor of {rot} per motor",
             f"servo {rate:g} Hz" + (" (the sampling rate)" if math.isclose(rate, srate) else "")
             + ", zero-order hold" + (", feedforward held with the feedback" if j.get("hold_feedforward") else ""),
             "no delay" if not j.get("delay_samples") else f"{int(j['delay_samples'])} samples of delay",
             "exact angles (no encoder quantisation)" if counts is None else f"encoder of {int(counts)} counts/rev",
             "no torque limit" if limit is None else f"torque limit {_pair(limit, '{:g}')} N m",
             f"modal damping {zeta:g}" + (" (undamped, as the thesis)" if zeta == 0 else "")]
    return "Loop: " + "; ".join(parts) + "."


def _span(rows: list[Row], what: Callable[[Row], float | None], fmt: str) -> str:
    """``what`` by bandwidth, ``a / b / c`` (rows of one feedforward and shaper)."""
    return " / ".join(cell(what(r), fmt) for r in rows)


def _findings(rows: list[Row]) -> list[str]:
    """Sentences computed from the table's rows."""
    out = []
    n_ok = sum(r.stable for r in rows)
    rho = [float(r.json["predicted_spectral_radius"]) for r in rows if r.json.get("predicted_spectral_radius") is not None]
    s = f"{n_ok} of {len(rows)} runs stable"
    if rho:
        s += f"; the pole analysis at the pick pose gives max |z| from {_radius(min(rho))} to {_radius(max(rho))}"
        if sim_settings(rows[0].entry)[1] == 0 and max(rho) >= 1.0 and max(rho) - 1.0 < 1e-4:
            s += (" (the undamped elastic modes on the unit circle, which the analysis reads as not asymptotically "
                  "stable)")
    out.append(s + ".")
    groups: dict[tuple, list[Row]] = {}
    for r in rows:
        groups.setdefault((r.shaper, r.feedforward), []).append(r)
    bws = [b for b in dict.fromkeys(r.bandwidth_hz for r in rows)]
    if all(b is not None for b in bws) and len(bws) > 1:
        head = " / ".join(f"{b:g}" for b in bws) + " Hz"
        err = "; ".join(f"{ff}, {sh}: {_span(g, lambda r: 1e6 * r.max_error_rad, '{:.3g}')} urad"
                        for (sh, ff), g in groups.items() if len(g) == len(bws))
        res = "; ".join(f"{ff}, {sh}: {_span(g, lambda r: r.residual_ratio, '{:.3g}')}"
                        for (sh, ff), g in groups.items() if len(g) == len(bws))
        if err:
            out.append(f"Largest tracking error of the two motors at {head} (feedforward, shaper): {err}.")
        if res:
            out.append(f"Residual vibration over the perfect controller's at {head}: {res}.")
    ok = [r for r in rows if r.json.get("residual_vibration_m") is not None]
    if ok:
        b = min(ok, key=lambda r: float(r.json["residual_vibration_m"]))
        bw = "explicit gains" if b.bandwidth_hz is None else f"{b.bandwidth_hz:g} Hz"
        out.append(f"Lowest residual vibration: {1e6 * float(b.json['residual_vibration_m']):.3g} um ({bw}, "
                   f"{b.feedforward} feedforward, shaper {b.shaper}).")
    return out


def _perfect_torques(idx: Index, rows: list[Row]) -> str:
    """The perfect controller's peak torques per shaper, from the simulate artefacts the rows
    name as upstream (when they are among the report's inputs), as a sentence."""
    sims = {e.art.identity: e for e in idx.by_stage("simulate")}
    per: dict[str, list[float]] = {}
    for r in rows:
        e = sims.get(r.entry.art.upstream.get("simulate", ""))
        if e is not None and "max_torque_nm" in e.art.json:
            per.setdefault(r.shaper, [float(x) for x in e.art.json["max_torque_nm"]])
    if not per:
        return ""
    parts = ", ".join(f"{_pair(v, '{:.1f}')} N m (shaper {sh})" for sh, v in per.items())
    return (f"Peak torque L / R of the perfect controller, whose model has no rotor: {parts}; the closed loop's "
            "includes the rotors' J_r qdd_a.")


#: a residual vibration within this fraction of the perfect controller's counts as equal to it
NEAR = 0.01


def _summary(tables: dict[str, list[Row]]) -> list[str]:
    """What the numbers show over all tables, counted from the rows."""
    rows = [r for rs in tables.values() for r in rs]
    out = []
    n_ok = sum(r.stable for r in rows)
    out.append(f"Over the {len(rows)} runs, {n_ok} are stable" + (": none diverged." if n_ok == len(rows) else "."))
    for ff in FEEDFORWARD_ORDER:
        for shaped in (False, True):
            g = [r for r in rows if r.feedforward == ff and (r.shaper != "none") == shaped and r.residual_ratio is not None]
            if not g:
                continue
            q = [r.residual_ratio for r in g]
            below, near = sum(x < 1.0 - NEAR for x in q), sum(abs(x - 1.0) <= NEAR for x in q)
            why = ""
            if below == len(g):
                why = (" (the loop yields to the elastic reaction and its damping takes energy out of the modes, "
                       "which the perfect controller, holding the joints on the plan, cannot)")
            elif not shaped and 2 * near > len(g):
                why = " (the loop follows the perfect controller's joint motion, and its ringing with it)"
            elif shaped and max(q) > 1.0 + NEAR:
                why = (" (the shaped plan leaves little vibration under the perfect controller; above it, what "
                       "remains is the loop's own tracking error)")
            out.append(f"With the {ff} feedforward{', shaped' if shaped else ', unshaped'}, the residual vibration is "
                       f"{min(q):.3g} to {max(q):.3g} times the perfect controller's: below it (by more than "
                       f"{100 * NEAR:g} %) in {below} of {len(g)} runs, within {100 * NEAR:g} % of it in {near}{why}.")
    ratios = []
    for rs in tables.values():
        by = {(r.shaper, r.bandwidth_hz, r.feedforward): r for r in rs}
        for (sh, bw, ff), r in by.items():
            if ff == "elastic" and (sh, bw, "rigid") in by and r.stable and by[(sh, bw, "rigid")].stable:
                ratios.append(by[(sh, bw, "rigid")].max_error_rad / r.max_error_rad)
    if ratios:
        out.append(f"At the same bandwidth and shaper, the elastic feedforward's largest tracking error is "
                   f"{min(ratios):.3g} to {max(ratios):.3g} times smaller than the rigid one's.")
    return out


def _csv(tables: dict[str, list[Row]]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["case", "path", "law", "shaper", "bandwidth_hz", "feedforward",
                "max_tracking_error_left_rad", "max_tracking_error_right_rad",
                "rms_tracking_error_left_rad", "rms_tracking_error_right_rad",
                "residual_vibration_m", "perfect_residual_vibration_m", "settling_time_s", "perfect_settling_time_s",
                "max_torque_left_nm", "max_torque_right_nm", "stable", "predicted_spectral_radius", "rotor_inertia_kg_m2",
                "servo_rate_hz", "artefact"])

    def rep(v):
        return "" if v is None else repr(float(v))

    for rows in tables.values():
        for r in rows:
            j = r.json
            w.writerow([r.entry.case.get("name"), r.entry.path, r.entry.law, r.shaper, rep(r.bandwidth_hz), r.feedforward,
                        *(rep(x) for x in j["max_tracking_error_rad"]), *(rep(x) for x in j["rms_tracking_error_rad"]),
                        rep(j.get("residual_vibration_m")), rep(j.get("perfect_residual_vibration_m")),
                        rep(j.get("settling_time_s")), rep(j.get("perfect_settling_time_s")),
                        *(rep(x) for x in j["max_torque_nm"]), str(bool(j.get("stable"))).lower(),
                        rep(j.get("predicted_spectral_radius")),
                        " ".join(repr(float(x)) for x in j.get("rotor_inertia_kg_m2") or ()), rep(j.get("servo_rate_hz")),
                        "" if r.entry.art.path is None else str(r.entry.art.path)])
    return buf.getvalue()


INTRO = (
    "The thesis simulates the robot under a perfect joint controller: the actuated angles follow the planned "
    "motion exactly and the inverse model (eqs. 2.49-2.50) gives the torques (chapter 4, `adeptsim simulate`). "
    "Here a sampled joint controller acts on the direct model (eq. 2.46) instead (`adeptsim track`, "
    "docs/control.md): each motor applies the feedforward plus a PD on its own joint angle, the joints lag, "
    "and the end effector vibrates as a result. Feedforward `rigid`: the rigid inverse dynamics of the planned "
    "motion; `elastic`: the perfect controller's torques; both plus the rotors' J_r qdd_a. The controller assumes "
    "a torque source with a rigid shaft on each joint, the actuated angle measured (collocated), no knowledge of "
    "the deflection, gains from the rigid reduced mass plus the rotor inertia at one pose. The thesis model has "
    "no motor rotor; without one a sampled PD is unstable for all but low bandwidths (docs/control.md), so the "
    "runs assume the rotor inertia given below. Residual vibration: max |X - X_static| after t_f; settling: "
    "after t_f, until |X - X_static| stays in the settling band; the perfect controller's columns are those of "
    "its simulate run, the same case with the same shaper. Stable: the run did not diverge (joint error below "
    "0.2 rad, deflection below 1 cm).")


def tracking_section(idx: Index, out_dir: Path, *, log: Callable[[str], None] | None = None) -> list[str]:
    """The section's Markdown lines (empty without ``track`` artefacts in ``idx``); writes
    ``out_dir/tables/closed_loop_tracking.csv``."""
    tables = collect(idx)
    if not tables:
        return []
    lines = [f"## {TITLE}", "", INTRO, ""]
    for rows in tables.values():
        e = rows[0].entry
        window, zeta, band = sim_settings(e)
        lines += [f"### {_title(e)}", "",
                  _loop_note(rows[0]) + f" Settling band {band * 1e6:g} um, {window:g} s hold after t_f.", "",
                  "| " + " | ".join(HEADER) + " |", "|---" * len(HEADER) + "|"]
        lines += ["| " + " | ".join(row_cells(r)) + " |" for r in rows]
        lines += ["", " ".join(_findings(rows) + ([t] if (t := _perfect_torques(idx, rows)) else [])), ""]
    lines += [" ".join(_summary(tables)), ""]
    write_atomic(Path(out_dir) / "tables" / CSV_NAME, _csv(tables))
    lines += [f"The rows at full precision: `tables/{CSV_NAME}`.", ""]
    if log:
        log(f"report: section '{TITLE}' from {sum(len(r) for r in tables.values())} track artefacts")
    return lines
