"""Report chapter "Beyond the thesis: vibration suppression" (issue 10; docs/shaping.md).

:func:`compute` runs, for sets 1-3 (Lame path), each law (7th degree, 1/8 trapezoid,
bang-bang) without and with each input shaper (modes 1 and 2, ``frequency: auto``), through
the full elastic simulation twice: undamped (residual vibration about the static
equilibrium after ``t_f``, peak elastic torque) and with 1 % modal damping (settling time
into a 20 um band, a 1 s hold); plus the sensitivity curves of set 2's bang-bang law
(:func:`adeptsim.stages.shape_stage.sensitivity_curves`).  It writes ``shaping.json`` (and
the residual histories of set 2, ``shaping_histories.json``) into a folder;
:func:`shaping_section` renders the chapter from the first ``shaping.json`` found under the
report's inputs (``make thesis`` computes it into ``outputs/thesis/artefacts/shaping``).

Run ``python -m adeptsim.report.shaping --out DIR [--quick]``.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
from typing import Callable

__all__ = ["TITLE", "compute", "shaping_section", "find_results", "table_lines", "VARIANTS", "LAWS", "SETS"]

TITLE = "Beyond the thesis: vibration suppression"
SETS = ("set1", "set2", "set3")
LAWS = {"poly7": ["profile.law=poly7"],
        "trapezoid_1_8": ["profile.law=trapezoid", "profile.accel_fraction=0.125"],
        "bangbang": ["profile.law=bangbang"]}
#: (label, shaper type or None, space)
VARIANTS = (("none", None, None), ("zv", "zv", "task"), ("zvd", "zvd", "task"), ("mzv", "mzv", "task"),
            ("ei", "ei", "task"), ("2hump_ei", "2hump_ei", "task"), ("zvd (path space)", "zvd", "path"))
DAMPED = ["simulation.damping_ratio=0.01", "simulation.settle_band=2e-5", "simulation.hold_time=1.0"]
RATIOS = (0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3)


def _overrides(law: str, shaper, space) -> list[str]:
    out = list(LAWS[law])
    if shaper is not None:
        out.append(f"profile.shaper={{type: {shaper}, modes: [1, 2], space: {space}}}")
    return out


def compute(out: Path, *, cases_dir: Path = Path("cases/thesis"), sets=SETS, laws=tuple(LAWS),
            variants=VARIANTS, damped: bool = True, ratios=RATIOS, sensitivity_shapers=("zv", "zvd", "ei"),
            progress: Callable[[float], None] | None = None, log: Callable[[str], None] | None = None) -> Path:
    """Run the chapter's simulations and write ``out/shaping.json`` atomically (module doc)."""
    from ..errors import AdeptError
    from ..spec import load_case
    from ..stages.shape_stage import run_case, sensitivity_curves

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows, hist = [], {}
    jobs = [(s, law, v) for s in sets for law in laws for v in variants]
    for k, (s, law, (label, shaper, space)) in enumerate(jobs):
        case_file = Path(cases_dir) / f"{s}.yaml"
        ov = _overrides(law, shaper, space)
        keep = s == "set2" and label in ("none", "zvd")
        row = {"set": s, "law": law, "shaper": label, "overrides": ov}
        try:  # a case the model refuses is reported in its row, the others still run
            r = run_case(load_case(case_file, ov), damping_ratio=0.0, history=keep)
            if keep:
                hist[f"{s}/{law}/{label}"] = r.pop("history")
            row.update(r)
            if damped:
                row["settling_time_1pct_s"] = run_case(load_case(case_file, ov + DAMPED))["settling_time_s"]
        except AdeptError as exc:
            row["error"] = str(exc)
        rows.append(row)
        if log:
            log(f"shaping: {s} {law} {label}: " + (row["error"] if "error" in row else
                                                   f"residual {1e6 * row['residual_vibration_m']:.3g} um"))
        if progress:
            progress((k + 1) / (len(jobs) + (1 if ratios else 0)))
    sens = None
    if ratios and sensitivity_shapers:
        case = load_case(Path(cases_dir) / "set2.yaml", LAWS["bangbang"])
        sens = sensitivity_curves(case, list(sensitivity_shapers), list(ratios), modes=(1, 2), space="task")
        sens["case"] = "set2, bangbang"
    if progress:
        progress(1.0)
    data = {"title": TITLE, "rows": rows, "sensitivity": sens,
            "settings": {"modes": [1, 2], "frequency": "auto", "damped": DAMPED if damped else None}}
    for name, obj in (("shaping_histories.json", hist), ("shaping.json", data)):
        tmp = out / f".{name}.tmp"
        tmp.write_text(json.dumps(obj, allow_nan=True))
        os.replace(tmp, out / name)
    return out / "shaping.json"


def find_results(inputs: list[Path]) -> Path | None:
    """The first ``shaping.json`` in (or under) the input folders, or None."""
    for p in inputs:
        p = Path(p)
        if p.is_file() and p.name == "shaping.json":
            return p
        if p.is_dir():
            hits = sorted(p.rglob("shaping.json"))
            if hits:
                return hits[0]
    return None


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
             "the shaped law over that of its base law alone (same base duration), robot frequencies scaled "
             "by r (Young's modulus x r^2), shaper designed for r = 1.", "",
             "| shaper | " + " | ".join(f"r = {x:g}" for x in r) + " |", "|---|" + "---|" * len(r)]
    for name, v in sens["shapers"].items():
        lines.append(f"| {name} | " + " | ".join(f"{x:.3f}" for x in v["residual_ratio"]) + " |")
    return lines


def shaping_section(inputs: list[Path], out_dir: Path, *, figures: bool = True,
                    log: Callable[[str], None] | None = None) -> list[str]:
    """The chapter's Markdown lines (empty without a ``shaping.json`` among the inputs)."""
    src = find_results(inputs)
    if src is None:
        return []
    data = json.loads(src.read_text())
    rows = data["rows"]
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
    if data.get("sensitivity"):
        lines += sensitivity_lines(data["sensitivity"]) + [""]
    if figures:
        from ..plot.shaping_figures import draw_residuals, draw_sensitivity

        fig_dir = Path(out_dir) / "figures"
        hist_file = src.parent / "shaping_histories.json"
        if data.get("sensitivity"):
            p = draw_sensitivity(data["sensitivity"], fig_dir / "shaping_sensitivity.png")
            lines += [f"![sensitivity]({p.relative_to(out_dir)})", ""]
        if hist_file.exists():
            p = draw_residuals(json.loads(hist_file.read_text()), fig_dir / "shaping_residuals.png")
            lines += [f"![residual vibration]({p.relative_to(out_dir)})", ""]
    if log:
        log(f"report: chapter '{TITLE}' from {src}")
    return lines


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=f"Compute the report chapter '{TITLE}'.")
    ap.add_argument("--out", type=Path, required=True, help="folder for shaping.json")
    ap.add_argument("--cases", type=Path, default=Path("cases/thesis"))
    ap.add_argument("--quick", action="store_true", help="set 2 only, no damping, no sensitivity (a check)")
    a = ap.parse_args(argv)
    kw = dict(sets=("set2",), damped=False, ratios=()) if a.quick else {}
    print(compute(a.out, cases_dir=a.cases, log=lambda m: print(m, flush=True), **kw))


if __name__ == "__main__":
    main()
