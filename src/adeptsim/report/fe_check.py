"""Report section "The model against finite elements", rendered from ``fecheck`` artefacts only.

``adeptsim reproduce`` runs them when Exudyn is installed
(:func:`adeptsim.study.reproduce.fecheck_runs`): for sets 1 and 2 with the 7th-degree law and the 1/8 trapezoid, the AMM without (the thesis's
model) and with two distal bending modes (linearised, the default of ``simulate``, and
nonlinear), each one ``fecheck --replay`` artefact: the FE replay of the same actuated angles
next to that AMM.  The section is rendered whenever such artefacts are among the report's
inputs.  Beyond the thesis, whose FEA checked frequencies and static deflections only.
(``bench/bench_fecheck.py`` times the same comparison and, with ``--diagnose`` and
``--convergence``, writes the studies of ``docs/convergence.md`` into its own output.)
"""

from __future__ import annotations

from ..atomic import atomic_path

from pathlib import Path
from typing import Callable

import numpy as np

from .index import Entry, Index

__all__ = ["fe_check_section", "fe_runs"]

TITLE = "The model against finite elements"
RUN_TITLES = {"set1-poly7": "set 1, poly7", "set1-trap8": "set 1, trapezoid 1/8",
              "set2-poly7": "set 2, poly7", "set2-trap8": "set 2, trapezoid 1/8"}
_LAW_TAGS = {"trapezoid_1_8": "trap8"}


def _model_key(e: Entry) -> str:
    nb = int(e.case["robot"]["distal"].get("n_bending_modes", 0))
    return f"bending_{nb}" + ("_nonlinear" if e.art.json.get("amm_formulation") == "nonlinear" else "")


def fe_runs(idx: Index) -> dict[str, dict[str, Entry]]:
    """The ``fecheck --replay`` artefacts of ``idx`` by run (``set1-poly7``, ...) and AMM variant
    (``bending_0``, ``bending_2``, ``bending_2_nonlinear``); runs in :data:`RUN_TITLES` order."""
    out: dict[str, dict[str, Entry]] = {}
    for e in idx.by_stage("fecheck"):
        if e.art.json.get("mode") != "replay":
            continue
        run = f"{e.case['name']}-{_LAW_TAGS.get(e.law, e.law)}"
        out.setdefault(run, {})[_model_key(e)] = e
    order = list(RUN_TITLES)
    return {k: out[k] for k in sorted(out, key=lambda k: (order.index(k) if k in order else len(order), k))}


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
                f"{100 * vib:.1f} % (bounds {100 * BOUNDS[0]:.0f} % and {100 * BOUNDS[1]:.0f} %: "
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


def _histories(per: dict[str, Entry]) -> dict | None:
    """The figure's histories from the artefacts of one run (None without ``bending_0`` and ``bending_2``)."""
    if "bending_0" not in per or "bending_2" not in per:
        return None
    a2 = per["bending_2"].art
    h = {"t": a2["replay/t"], "i_f": int(a2.attrs["i_f"]), "fe_tau": a2["replay/fe_tau"], "fe_X": a2["replay/fe_X"],
         "X_desired": a2["replay/X_desired"]}
    for key, tag in (("bending_0", "amm0"), ("bending_2", "amm2"), ("bending_2_nonlinear", "amm2nl")):
        if key in per:
            h[f"{tag}_tau"], h[f"{tag}_X"] = per[key].art["replay/amm_tau"], per[key].art["replay/amm_X"]
    return h


def _figure(h: dict, out: Path, title: str) -> None:
    """Torques and end-effector error of FE and AMM overlaid; with the nonlinear AMM in the
    histories, a third panel zooms on the peak torque of the motor where AMM and FE differ most."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = h["t"]
    nl = "amm2nl_tau" in h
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
    try:
        with atomic_path(out, ".png") as tmp:
            fig.savefig(tmp, dpi=110)
    finally:
        plt.close(fig)


def fe_check_section(idx: Index, out_dir: Path, *, figures: bool = True,
                     log: Callable[[str], None] | None = None) -> list[str]:
    """Markdown lines of the section, or ``[]`` without ``fecheck --replay`` artefacts of the
    linearised AMM with two distal bending modes (each run's FE reference) in ``idx``."""
    found = {run: per for run, per in fe_runs(idx).items() if "bending_2" in per and "bending_0" in per}
    if not found:
        return []
    runs = {run: {**{k: e.art.json for k, e in per.items()},
                  "n_elements": f"{per['bending_2'].art.json['n_elements']} el/link"} for run, per in found.items()}
    lines = [f"## {TITLE}", "",
             "Beyond the thesis (its FEA checked frequencies and static deflections only): the actuated angles "
             "q_a(t) of each cycle are imposed on an Exudyn FE model of the five-bar (ANCF cable elements, pins, "
             "payload point mass, gravity, started from static equilibrium; `adeptsim fecheck --replay`, one "
             "artefact per case and AMM variant).  'vs FE' is AMM / FE - 1.", ""]
    lines += _table(runs) + [""] + _verdict(runs) + [""]
    if figures:
        for run, per in found.items():
            h = _histories(per)
            fig = out_dir / "figures" / f"fe_check_{run}.png"
            _figure(h, fig, RUN_TITLES.get(run, run))
            lines += [f"![FE check {run}]({fig.relative_to(out_dir)})", ""]
            if log:
                log(f"figure {fig}")
    return lines
