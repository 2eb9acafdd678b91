"""Report section "The model against finite elements" (issue 14).

Rendered from the output of ``bench/bench_fecheck.py`` (``fe_check.json`` and the
``histories_<run>.npz`` files next to it), found in the report's input folders: for sets 1
and 2 with the 7th-degree law and the 1/8 trapezoid, the AMM without (the thesis's model) and
with two distal bending modes against one FE replay of the same actuated angles.  Beyond the
thesis, whose FEA checked frequencies and static deflections only.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Callable

import numpy as np

__all__ = ["find_results", "fe_check_section"]

TITLE = "The model against finite elements"
RUN_TITLES = {"set1-poly7": "set 1, poly7", "set1-trap8": "set 1, trapezoid 1/8",
              "set2-poly7": "set 2, poly7", "set2-trap8": "set 2, trapezoid 1/8"}


def find_results(inputs: list[Path]) -> Path | None:
    """The first ``fe_check.json`` in (or under) the input folders, or None."""
    for p in inputs:
        p = Path(p)
        if p.is_file() and p.name == "fe_check.json":
            return p
        if p.is_dir():
            hits = sorted(p.rglob("fe_check.json"))
            if hits:
                return hits[0]
    return None


def _pct(v) -> str:
    return "-" if v is None else f"{100 * v:+.1f} %"


def _table(runs: dict) -> list[str]:
    lines = ["| case | model | peak torque L / R [N m] | vs FE | residual vibration [um] | vs FE | "
             "hold max deviation [um] | RMS accel error [m/s^2] |",
             "|---|---|---|---|---|---|---|---|"]
    for run, per in runs.items():
        fe = per["bending_2"]
        name = RUN_TITLES.get(run, run)
        tq = fe["fe_peak_torque_nm"]
        lines.append(f"| {name} | FE ({per.get('n_elements', '')}) | {tq[0]:.2f} / {tq[1]:.2f} | | "
                     f"{1e6 * fe['fe_residual_vibration_m']:.2f} | | {1e6 * fe['fe_hold_max_deviation_m']:.2f} | "
                     f"{fe['fe_rms_accel_error_m_s2']:.3f} |")
        for nb, label in ((0, "AMM, thesis (rigid distal bending)"), (2, "AMM, 2 distal bending modes")):
            r = per[f"bending_{nb}"]
            a = r["amm_peak_torque_nm"]
            rel = " / ".join(_pct(v) for v in r["rel_peak_torque"])
            lines.append(f"| {name} | {label} | {a[0]:.2f} / {a[1]:.2f} | {rel} | "
                         f"{1e6 * r['amm_residual_vibration_m']:.2f} | {_pct(r['rel_residual_vibration'])} | "
                         f"{1e6 * r['amm_hold_max_deviation_m']:.2f} | {r['amm_rms_accel_error_m_s2']:.3f} |")
    return lines


def _verdict(runs: dict) -> list[str]:
    worst = {nb: (max(abs(v) for per in runs.values() for v in per[f"bending_{nb}"]["rel_peak_torque"]),
                  max(abs(per[f"bending_{nb}"]["rel_residual_vibration"] or 0) for per in runs.values()))
             for nb in (0, 2)}
    ok = worst[2][0] <= 0.05 and worst[2][1] <= 0.10
    over = [RUN_TITLES.get(run, run) for run, per in runs.items()
            if max(abs(v) for v in per["bending_2"]["rel_peak_torque"]) > 0.05
            or abs(per["bending_2"]["rel_residual_vibration"] or 0) > 0.10]
    return [
        f"With two distal bending modes the AMM's peak torques are within {100 * worst[2][0]:.1f} % of the FE "
        f"model's and its residual vibration within {100 * worst[2][1]:.1f} % (issue bounds: 5 % and 10 %: "
        f"{'met' if ok else 'NOT met by ' + ', '.join(over)}).  The thesis's model (distal links rigid in bending) is off by up to "
        f"{100 * worst[0][0]:.1f} % in peak torque and {100 * worst[0][1]:.1f} % in residual vibration.",
        "",
        "Why: a distal link pinned at both ends bends at about 480 Hz alone and at 480-800 Hz in the "
        "mechanism (489 and 559 Hz at the pick and place points), and that flexibility also lowers the first "
        "two frequencies (f1 by 0.9-1.4 % along the cycle with the 100 g payload; `docs/convergence.md`).  The cycles ring at f1 and f2 during the motion (the torque histories "
        "below), so a model whose f1 is about 1 % too high drifts out of phase with the FE model after a "
        "few periods: the peaks, where the rigid-body torque and the ringing add up, and the amplitude of the "
        "beating of the two modes in the hold come out different; with the 6 kg payload of set 2 the "
        "payload dominates the first modes and the thesis's model is much closer.  With the distal bending modes the AMM's "
        "frequencies are within 0.7 % of the FE model's and its histories stay in phase with it.  "
        "See `docs/distal_bending.md`.",
    ]


def _figure(hist_path: Path, out: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    h = np.load(hist_path)
    t = h["t"]
    fig, ax = plt.subplots(2, 1, figsize=(8, 6.4), sharex=True)
    for j, side in enumerate(("left", "right")):
        ls = "-" if j == 0 else "--"
        ax[0].plot(t, h["amm0_tau"][:, j], ls, color="tab:red", lw=0.9, label=f"AMM thesis, {side}")
        ax[0].plot(t, h["amm2_tau"][:, j], ls, color="tab:blue", lw=1.8, label=f"AMM + distal bending, {side}")
        ax[0].plot(t, h["fe_tau"][:, j], ls, color="k", lw=0.7, label=f"FE, {side}")
    ax[0].set_ylabel("motor torque [N m]")
    ax[0].legend(fontsize=7, ncol=3, loc="best")
    for key, color, lw, label in (("amm0_X", "tab:red", 0.9, "AMM thesis"),
                                  ("amm2_X", "tab:blue", 1.8, "AMM + distal bending"), ("fe_X", "k", 0.7, "FE")):
        err = np.linalg.norm(h[key] - h["X_desired"], axis=1)
        ax[1].plot(t, 1e6 * err, color=color, lw=lw, label=label)
    tf = t[int(h["i_f"])]
    for a in ax:
        a.axvline(tf, color="0.5", lw=0.8, ls=":")
        a.grid(alpha=0.3)
    ax[1].set_ylabel("|X - X_desired| [um]")
    ax[1].set_xlabel("t [s] (dotted: end of the motion, then the hold)")
    ax[1].legend(fontsize=7, loc="best")
    fig.suptitle(f"{title}: FE replay of the same actuated angles")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.stem}.tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    tmp.replace(out)


def fe_check_section(inputs: list[Path], out_dir: Path, *, figures: bool = True,
                     log: Callable[[str], None] | None = None) -> list[str]:
    """Markdown lines of the section, or ``[]`` when no ``fe_check.json`` is among the inputs."""
    path = find_results(inputs)
    if path is None:
        return []
    data = json.loads(path.read_text())
    runs = {k: dict(v, n_elements=f"{data.get('n_elements', '?')} el/link") for k, v in data.get("runs", {}).items()}
    if not runs:
        return []
    lines = [f"## {TITLE}", "",
             "Beyond the thesis (its FEA checked frequencies and static deflections only): the actuated angles "
             "q_a(t) of each cycle are imposed on an Exudyn FE model of the five-bar (ANCF cable elements, pins, "
             f"payload point mass, gravity, started from static equilibrium; `adeptsim fecheck`), from `{path}`.  "
             "'vs FE' is AMM / FE - 1.", ""]
    lines += _table(runs) + [""] + _verdict(runs) + [""]
    conv = data.get("convergence") or {}
    if conv:
        lines += ["FE convergence (set 1, poly7): " + "; ".join(
            f"{k}: peak {v['fe_peak_torque_nm'][0]:.3f} / {v['fe_peak_torque_nm'][1]:.3f} N m, residual "
            f"{1e6 * v['fe_residual_vibration_m']:.3f} um" for k, v in conv.items()), ""]
    if figures:
        for run in runs:
            hp = path.parent / f"histories_{run}.npz"
            if hp.exists():
                fig = out_dir / "figures" / f"fe_check_{run}.png"
                _figure(hp, fig, RUN_TITLES.get(run, run))
                lines += [f"![FE check {run}]({fig.relative_to(out_dir)})", ""]
                if log:
                    log(f"figure {fig}")
    return lines
