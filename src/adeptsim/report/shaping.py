"""Report chapter "Beyond the thesis: vibration suppression" (docs/shaping.md), rendered from
artefacts only.

For sets 1-3 (Lame path), each law (7th degree, 1/8 trapezoid, bang-bang) without and with each
input shaper (modes 1 and 2, ``frequency: auto``) is one ``shaping`` artefact
(:mod:`adeptsim.stages.shaping_stage`: the full elastic simulation undamped, residual
vibration about the static equilibrium after ``t_f`` and peak elastic torque, and with 1 %
modal damping, the settling time into a 20 um band held for 1 s; set 2's unshaped and ZVD rows
keep their residual history); the sensitivity curves of set 2's bang-bang law are its ``shape``
artefact.  ``adeptsim reproduce`` runs them (:func:`adeptsim.study.reproduce.shaping_runs`);
:func:`shaping_section` renders the chapter from those found among the report's artefacts.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Callable

from .index import Entry, Index

__all__ = ["TITLE", "shaping_section", "chapter_rows", "sensitivity_of", "table_lines", "LAW_ORDER",
           "SHAPER_ORDER"]

TITLE = "Beyond the thesis: vibration suppression"
#: Display order of the laws and of the shaper rows in a set's table (others follow, by name).
LAW_ORDER = ("poly7", "trapezoid_1_8", "bangbang")
SHAPER_ORDER = ("none", "zv", "zvd", "mzv", "ei", "2hump_ei", "zvd (path space)")
METRICS = ("residual_vibration_m", "max_torque_nm", "settling_time_s", "cycle_time_s", "shaper_duration_s",
           "path_deviation_m", "settling_time_1pct_s")


def _rank(order, v) -> tuple:
    return (order.index(v), "") if v in order else (len(order), str(v))


def _row(e: Entry) -> dict:
    """One table row of a ``shaping`` artefact: its set, law and shaper label, and its metrics
    from the summary (exact floats, non-finite values kept)."""
    j = e.art.json
    row = {"set": j.get("set", e.case["name"]), "law": e.law, "shaper": j["shaper"]}
    if "error" in j:
        row["error"] = j["error"]
        return row
    for k in METRICS:
        if k in e.art.summary:
            v = float(e.art.summary[k])
            row[k] = None if k == "path_deviation_m" and math.isnan(v) else v
    if "history/t" in e.art.datasets:
        row["history"] = {"t": e.art["history/t"].tolist(), "deviation": e.art["history/deviation"].tolist()}
    return row


def chapter_rows(idx: Index) -> list[dict]:
    """The rows of every ``shaping`` artefact, ordered by set, law and shaper (one per row: the
    last found of equal keys)."""
    rows = {}
    for e in idx.by_stage("shaping"):
        r = _row(e)
        rows[(r["set"], r["law"], r["shaper"])] = r
    return sorted(rows.values(), key=lambda r: (str(r["set"]), _rank(LAW_ORDER, r["law"]),
                                                _rank(SHAPER_ORDER, r["shaper"])))


def sensitivity_of(idx: Index) -> dict | None:
    """The sensitivity curves of the last ``shape`` artefact (ratios, and per shaper the shaped
    residual over the unshaped base law's at r = 1 with that reference), or None."""
    e = idx.one("shape")
    if e is None:
        return None
    a, j = e.art, e.art.json
    return {"ratios": a["sensitivity/ratios"].tolist(), "modes": j["modes"], "space": j["space"],
            "case": f"{e.case['name']}, {e.law}",
            "shapers": {s: {"relative_residual": a[f"sensitivity/{s}/relative_residual"].tolist(),
                            "reference_residual_m": float(a[f"sensitivity/{s}/reference_residual"])}
                        for s in j["shapers"]}}


def _num(v, scale=1.0, fmt="{:.3g}") -> str:
    if v is None or v != v:
        return "-"
    if v == float("inf"):
        return "not settled"
    return fmt.format(v * scale)


def table_lines(rows: list[dict], set_name: str) -> list[str]:
    """The Markdown table of one set: each law without and with each shaper."""
    lines = ["| law | shaper | cycle time [s] | shaper [ms] | peak elastic torque [N m] | vs unshaped | "
             "residual vibration [um] | reduction | settling, 1 % damping, 20 um [s] | path deviation [mm] |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    base = {r["law"]: r for r in rows if r["set"] == set_name and r["shaper"] == "none"}
    for r in (r for r in rows if r["set"] == set_name):
        if "error" in r:
            lines.append(f"| {r['law']} | {r['shaper']} | failed: {r['error']} |" + " |" * 7)
            continue
        b = base.get(r["law"])
        b = None if b is None or "error" in b else b
        dt = "" if b is None or r is b else f"{100 * (r['max_torque_nm'] / b['max_torque_nm'] - 1):+.1f} %"
        red = "" if b is None or r is b else f"{100 * (1 - r['residual_vibration_m'] / b['residual_vibration_m']):.1f} %"
        lines.append(f"| {r['law']} | {r['shaper']} | {r['cycle_time_s']:.3f} | {1e3 * r['shaper_duration_s']:.1f} | "
                     f"{r['max_torque_nm']:.2f} | {dt} | {_num(r['residual_vibration_m'], 1e6)} | {red} | "
                     f"{_num(r.get('settling_time_1pct_s'), 1.0, '{:.3f}')} | {_num(r['path_deviation_m'], 1e3, '{:.3f}')} |")
    return lines


def sensitivity_lines(sens: dict) -> list[str]:
    r = sens["ratios"]
    lines = [f"Sensitivity ({sens['case']}, modes {sens['modes']}, {sens['space']} space): residual vibration of "
             "the shaped law on a robot whose frequencies are scaled by r (Young's modulus x r^2), over the "
             "residual of its base law alone (same base duration) at r = 1, the robot the shaper is designed for "
             "(one reference per shaper, given in the last column).", "",
             "| shaper | " + " | ".join(f"r = {x:g}" for x in r) + " | reference [um] |",
             "|---|" + "---|" * (len(r) + 1)]
    for name, v in sens["shapers"].items():
        lines.append(f"| {name} | " + " | ".join(f"{x:.3f}" for x in v["relative_residual"])
                     + f" | {_num(v.get('reference_residual_m'), 1e6)} |")
    return lines


def shaping_section(idx: Index, out_dir: Path, *, figures: bool = True,
                    log: Callable[[str], None] | None = None) -> list[str]:
    """The chapter's Markdown lines (empty without ``shaping`` artefacts in ``idx``)."""
    rows = chapter_rows(idx)
    if not rows:
        return []
    sens = sensitivity_of(idx)
    lines = [f"## {TITLE}", "",
             "The thesis names input shaping and optimal trajectories as future work. Each law of sets 1-3 "
             "(Lame path) is run through the elastic model without and with an input shaper for modes 1 and 2 "
             "(frequencies from the modal model along the trajectory, a time-varying shaper; docs/shaping.md), "
             "at the same total cycle time (the base law is shortened by the shaper). Residual vibration: "
             "max |X - X_static| after t_f, undamped; settling: 1 % modal damping, 20 um band, 1 s hold. "
             "Shaping is done in task space (X(t) convolved, the corners cut by the path deviation given); "
             "the path-space row keeps the end effector on the path but leaves the corner (centripetal) "
             "excitation unshaped, which is why it cancels far less.", ""]
    for s in dict.fromkeys(r["set"] for r in rows):
        lines += [f"### {s}", ""] + table_lines(rows, s) + [""]
    if sens:
        lines += sensitivity_lines(sens) + [""]
    if figures:
        from ..plot.shaping_figures import draw_residuals, draw_sensitivity

        fig_dir = Path(out_dir) / "figures"
        hist = {f"{r['set']}/{r['law']}/{r['shaper']}": r["history"] for r in rows if "history" in r}
        if sens:
            p = draw_sensitivity(sens, fig_dir / "shaping_sensitivity.png")
            lines += [f"![sensitivity]({p.relative_to(out_dir)})", ""]
        if hist:
            p = draw_residuals(hist, fig_dir / "shaping_residuals.png")
            lines += [f"![residual vibration]({p.relative_to(out_dir)})", ""]
    if log:
        log(f"report: chapter '{TITLE}' from {len(rows)} shaping artefacts")
    return lines
