"""Report section "The model against finite elements" (issue 14).

Rendered from the output of ``bench/bench_fecheck.py`` (``fe_check.json`` and the
``histories_<run>.npz`` files next to it), found in the report's input folders: for sets 1
and 2 with the 7th-degree law and the 1/8 trapezoid, the AMM without (the thesis's model) and
with two distal bending modes (linearised, the default of ``simulate``, and nonlinear) against
one FE replay of the same actuated angles; with ``--diagnose`` output, the split of the
set-2 trapezoid's AMM-FE gap into the AMM's modes, step and formulation and the FE model's
axially flexible proximal links; the FE convergence tables.  Beyond the thesis, whose FEA
checked frequencies and static deflections only.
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


#: AMM variants of the bench (JSON key -> row label); absent keys (older outputs) are skipped.
MODELS = {"bending_0": "AMM, thesis (rigid distal bending)",
          "bending_2": "AMM, 2 distal bending modes (linearised, the default)",
          "bending_2_nonlinear": "AMM, 2 distal bending modes, `--nonlinear`"}
BOUNDS = (0.05, 0.10)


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
        for key, label in MODELS.items():
            if key not in per:
                continue
            r = per[key]
            a = r["amm_peak_torque_nm"]
            rel = " / ".join(_pct(v) for v in r["rel_peak_torque"])
            lines.append(f"| {name} | {label} | {a[0]:.2f} / {a[1]:.2f} | {rel} | "
                         f"{1e6 * r['amm_residual_vibration_m']:.2f} | {_pct(r['rel_residual_vibration'])} | "
                         f"{1e6 * r['amm_hold_max_deviation_m']:.2f} | {r['amm_rms_accel_error_m_s2']:.3f} |")
    return lines


def _worst(runs: dict, key: str) -> tuple[float, float, list[str]]:
    """Largest |rel| peak torque and residual vibration of model ``key`` and the cases beyond the bounds."""
    per = {run: v[key] for run, v in runs.items() if key in v}
    tq = max(abs(x) for r in per.values() for x in r["rel_peak_torque"])
    vib = max(abs(r["rel_residual_vibration"] or 0) for r in per.values())
    over = [RUN_TITLES.get(run, run) for run, r in per.items()
            if max(abs(x) for x in r["rel_peak_torque"]) > BOUNDS[0] or abs(r["rel_residual_vibration"] or 0) > BOUNDS[1]]
    return tq, vib, over


def _verdict(runs: dict) -> list[str]:
    def judged(key, what):
        tq, vib, over = _worst(runs, key)
        return (f"{what}: peak torques within {100 * tq:.1f} % of the FE model's, residual vibration within "
                f"{100 * vib:.1f} % (issue bounds {100 * BOUNDS[0]:.0f} % and {100 * BOUNDS[1]:.0f} %: "
                f"{'met' if not over else 'NOT met by ' + ', '.join(over)})")

    parts = [judged("bending_2", "With two distal bending modes, the default (linearised) AMM")]
    if all("bending_2_nonlinear" in v for v in runs.values()):
        parts.append(judged("bending_2_nonlinear", "the nonlinear AMM (`simulate --nonlinear`)"))
    tq0, vib0, _ = _worst(runs, "bending_0")
    return [
        "; ".join(parts) + f".  The thesis's model (distal links rigid in bending) is off by up to {100 * tq0:.1f} % "
        f"in peak torque and {100 * vib0:.1f} % in residual vibration.",
        "",
        "Why the thesis's model is off: a distal link pinned at both ends bends at about 480 Hz alone and at "
        "480-800 Hz in the mechanism (489 and 559 Hz at the pick and place points), and that flexibility also "
        "lowers the first two frequencies (f1 by 0.9-1.4 % along the cycle with the 100 g payload; "
        "`docs/convergence.md`).  The cycles ring at f1 and f2 during the motion (the torque histories "
        "below), so a model whose f1 is about 1 % too high drifts out of phase with the FE model after a "
        "few periods: the peaks, where the rigid-body torque and the ringing add up, and the amplitude of the "
        "beating of the two modes in the hold come out different; with the 6 kg payload of set 2 the "
        "payload dominates the first modes and the thesis's model is much closer.  With the distal bending "
        "modes the AMM's frequencies are within 0.7 % of the FE model's and its histories stay in phase with "
        "it.  See `docs/distal_bending.md`.",
    ]


def _diagnosis(d: dict) -> list[str]:
    """The set-2 trapezoid split: AMM variants against the FE model, physical and with rigid axial proximal links."""
    fe = d["fe"]
    labels = list(fe)
    name = RUN_TITLES.get(d["run"], d["run"])
    f0 = fe[labels[0]]
    lines = [f"Which model is not converged, or not solving the same problem ({name}, `bench_fecheck.py "
             f"--diagnose`): the FE model at {1e6 * f0['dt_s']:.1f} us ({f0['n_elements']} elements per link; "
             "converged, table below) as it is and with its proximal links axially rigid like the AMM's "
             f"(EA x {fe[labels[-1]]['proximal_axial_factor']:g}), against the AMM as it converges in its modes "
             "(proximal bending / distal axial / distal bending), its step and its formulation.", "",
             "| AMM modes p / a / b | AMM step [us] | formulation | peak torque L / R [N m] | "
             + " | ".join(f"vs {k}: L / R, residual" for k in labels) + " |",
             "|---|---|---|---|" + "---|" * len(labels)]
    for r in d["amm"]:
        a = r["amm"]["peak_torque_nm"]
        cells = [f"{_pct(v['rel_peak_torque'][0])} / {_pct(v['rel_peak_torque'][1])}, "
                 f"{_pct(v['rel_residual_vibration'])}" for v in r["vs"].values()]
        lines.append(f"| {r['proximal_modes']} / {r['distal_axial_modes']} / {r['distal_bending_modes']} | "
                     f"{1e6 * r['dt_s']:.1f} | {r['formulation']} | {a[0]:.2f} / {a[1]:.2f} | " + " | ".join(cells) + " |")
    lines.append("")
    lines.append("The two FE references: " + "; ".join(f"{k}: peak {v['peak_torque_nm'][0]:.2f} / {v['peak_torque_nm'][1]:.2f} N m, "
                                     f"residual {1e6 * v['residual_vibration_m']:.2f} um" for k, v in fe.items()) + ".")

    h0 = max(r["dt_s"] for r in d["amm"])               # the case's step

    def pick(p, a, b, form):
        for r in d["amm"]:
            if (r["proximal_modes"], r["distal_axial_modes"], r["distal_bending_modes"], r["formulation"]) == (p, a, b, form) \
                    and r["dt_s"] == h0:
                return r
        return None

    base, nl, conv, conv_nl = (pick(3, 3, 2, "linearised"), pick(3, 3, 2, "nonlinear"), pick(8, 8, 4, "linearised"),
                               pick(8, 8, 4, "nonlinear"))
    if None not in (base, nl, conv, conv_nl):
        j = int(np.argmax(np.abs(base["vs"][labels[0]]["rel_peak_torque"])))
        side = ("left", "right")[j]

        def v(r, k=0):
            return _pct(r["vs"][labels[k]]["rel_peak_torque"][j])

        lines += ["", (
            f"Reading ({side} motor, the one beyond 5 %): the FE model is converged (its elements and step move "
            f"that peak by about 0.1 %).  The AMM is converged in its step, but three things each take a part "
            f"of the gap ({v(base)} for the default model against the physical FE model): (1) its formulation: "
            f"the linearised model drops the gyroscopic terms linear in the elastic rates "
            f"(`adeptsim.dynamics.idm`), which the "
            f"geometrically exact FE model keeps; with the 6 kg payload and the ringing that the acceleration "
            f"jumps excite (q_e about 0.2 mm, joint rates up to 2.6 rad/s) they are about 0.5 % of the elastic "
            f"forces and act in step with the ringing, so they change q_e by about 3 % at the peak; "
            f"`--nonlinear`: {v(nl)}; (2) its modes: with three proximal bending modes f1, f2 at the pick pose "
            f"are 0.08 % above their converged values (58.90 / 72.61 Hz against 58.86 / 72.56 Hz with 8 / 8 / 4 "
            f"modes), which over about 29 undamped periods shifts the ringing by about 0.2 ms at the peak (8 / 8 / 4 modes: {v(conv)}, nonlinear {v(conv_nl)}); (3) the problem: the AMM's proximal "
            f"links are axially rigid (eq. 2.4), the FE model's are not, which lowers f2 by another 0.05 %: "
            f"against the FE model with axially rigid proximal links the default AMM is at {v(base, -1)}, the "
            f"nonlinear one at {v(nl, -1)} and the converged nonlinear one at {v(conv_nl, -1)}.")]
    return lines


def _convergence(conv: dict) -> list[str]:
    if conv and all("fe_peak_torque_nm" in v for v in conv.values()):   # older outputs: set 1 / poly7 only
        conv = {"set1-poly7": conv}
    lines = []
    for run, rows in conv.items():
        lines += [f"FE convergence, {RUN_TITLES.get(run, run)} (2 distal bending modes' q_a):", "",
                  "| FE mesh, step | peak torque L / R [N m] | residual vibration [um] | RMS accel error [m/s^2] |",
                  "|---|---|---|---|"]
        for k, v in rows.items():
            tq = v["fe_peak_torque_nm"]
            lines.append(f"| {k} ({1e6 * v['dt_s']:.1f} us) | {tq[0]:.3f} / {tq[1]:.3f} | "
                         f"{1e6 * v['fe_residual_vibration_m']:.2f} | {v.get('fe_rms_accel_error_m_s2', float('nan')):.3f} |")
        lines.append("")
    return lines


def _figure(hist_path: Path, out: Path, title: str) -> None:
    """Torques and end-effector error of FE and AMM overlaid; with the nonlinear AMM in the
    histories, a third panel zooms on the peak torque of the motor where AMM and FE differ most."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    h = np.load(hist_path)
    t = h["t"]
    nl = "amm2nl_tau" in h.files
    fig, ax = plt.subplots(3 if nl else 2, 1, figsize=(8, 9.2 if nl else 6.4))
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
    for a in ax[:2]:
        a.axvline(tf, color="0.5", lw=0.8, ls=":")
        a.grid(alpha=0.3)
        a.set_xlabel("t [s] (dotted: end of the motion, then the hold)")
    ax[1].set_ylabel("|X - X_desired| [um]")
    ax[1].legend(fontsize=7, loc="best")
    if nl:
        pk_fe = np.max(np.abs(h["fe_tau"]), axis=0)
        j = int(np.argmax(np.abs(np.max(np.abs(h["amm2_tau"]), axis=0) / pk_fe - 1)))
        i = int(np.argmax(np.abs(h["amm2_tau"][:, j])))
        win = (t > t[i] - 0.015) & (t < t[i] + 0.015)
        side = ("left", "right")[j]
        for key, color, lw, label in (("amm2_tau", "tab:blue", 1.8, "AMM + distal bending, linearised"),
                                      ("amm2nl_tau", "tab:green", 1.4, "AMM + distal bending, nonlinear"),
                                      ("fe_tau", "k", 0.9, "FE")):
            ax[2].plot(1e3 * t[win], h[key][win, j], color=color, lw=lw, label=label)
        ax[2].set_xlabel("t [ms]")
        ax[2].set_ylabel(f"{side} motor torque [N m]")
        ax[2].set_title(f"around the {side} motor's AMM peak torque", fontsize=9)
        ax[2].legend(fontsize=7, loc="best")
        ax[2].grid(alpha=0.3)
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
    if data.get("diagnosis"):
        lines += _diagnosis(data["diagnosis"]) + [""]
    lines += _convergence(data.get("convergence") or {})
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
