"""Figures of one artefact of the dynamic stages (``simulate``, ``shape``, ``fecheck``) for
``adeptsim plot``; registered in :data:`adeptsim.plot.artifact_figures.ARTIFACT_FIGURES` when
:mod:`adeptsim.plot.artifact_figures` is imported (same conventions as there)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ..artifacts import Artifact
from . import style as S
from .artifact_figures import _SIDES, _describe, _length_unit, _mark_tf, figure_for


# ----------------------------------------------------------------------------- simulate
def _elastic_blocks(art: Artifact) -> list[tuple[str, int]]:
    """(label, column of the first mode) of each link's block of ``sim/q_e``: the order is
    q_e11 (left proximal), q_e12 (left distal), q_e21 (right proximal), q_e22 (right distal)."""
    c = S.case_of(art)
    n = art["sim/q_e"].shape[1]
    n_p = int(c.get("robot", {}).get("proximal", {}).get("n_modes", n // 4))
    n_d = n // 2 - n_p
    starts = (0, n_p, n_p + n_d, 2 * n_p + n_d)
    names = ("left proximal $q_{e11,1}$", "left distal $q_{e12,1}$", "right proximal $q_{e21,1}$",
             "right distal $q_{e22,1}$")
    return [(nm, s) for nm, s in zip(names, starts) if s < n]


def _draw_settling(ax, art: Artifact, tf: float) -> None:
    """``|X - X_static|`` (log) with the settle band around the static equilibrium: the
    quantity and the band of ``settling_time_s`` (dynamics/metrics.py), and where it settles."""
    t = art["sim/t"]
    X_static = np.asarray(art["sim/X_static"], dtype=float).reshape(-1, 2)[-1]
    after = t >= tf  # the settle window (before t_f the robot is on its way, not near X_static)
    t, dev = t[after], np.linalg.norm(art["sim/X_actual"][after] - X_static[None, :], axis=1)
    scale, unit = 1e6, "µm"
    band = S.case_of(art).get("simulation", {}).get("settle_band")
    top = max(float(np.max(dev)) if dev.size else 0.0, float(band or 0.0))
    floor = max(min(top * 1e-3, 0.1 * float(band or top)), 1e-9)
    ax.semilogy(t, np.maximum(dev, floor) * scale, color="k", lw=1.0,
                label="|X − X$_{static}$| after $t_f$ (deviation from the static equilibrium)")
    settle = art.json.get("settling_time_s")
    if band is not None:
        ax.axhspan(floor * scale, float(band) * scale, **S.SETTLE_SPAN,
                   label=f"settle band {float(band) * scale:.3g} {unit} about the static equilibrium")
        ax.axhline(float(band) * scale, color="tab:purple", lw=0.8, ls=":")
    if settle is not None and 0 < settle < float("inf"):
        ax.axvline(tf + settle, color="tab:purple", lw=1.0, ls="--", label=f"settled: $t_f$ + {settle * 1e3:.3g} ms")
    off = art.json.get("static_offset_m")
    otxt = f"; static equilibrium {off * scale:.3g} {unit} from the place point" if off is not None else ""
    stxt = ("not settled within the window" if settle is None
            else "inside the band from $t_f$ on" if settle == 0 else f"settled {settle * 1e3:.3g} ms after $t_f$")
    ax.set_ylim(floor * scale, top * scale * 3.0)
    ax.set_xlim(tf, max(float(t[-1]), tf + 1e-9) if t.size else tf + 1e-9)
    ax.set_xlabel("time t [s] (the settle window, from $t_f$)")
    ax.legend(loc="lower left", fontsize=7, ncols=2, framealpha=0.9)
    S.plain_log_ticks(ax)
    ax.set_ylabel(f"|X − X$_{{static}}$| [{unit}] (log)")
    ax.set_title(f"(c) settling, judged about the static equilibrium: {stxt}{otxt}", loc="left")


@figure_for("simulate")
def _draw_simulate(art: Artifact) -> Figure:
    t = art["sim/t"]
    tf = float(art.attrs.get("cycle_time_s", S.case_of(art)["profile"]["cycle_time"]))
    t_end = float(t[-1])
    fig = Figure(figsize=(9.0, 13.5), layout="constrained")
    gs = fig.add_gridspec(5, 1, height_ratios=[1.0, 1.0, 0.9, 1.0, 0.9])
    ax_tau = fig.add_subplot(gs[0])
    ax_err = fig.add_subplot(gs[1], sharex=ax_tau)
    ax_set = fig.add_subplot(gs[2])
    ax_qe = fig.add_subplot(gs[3], sharex=ax_tau)
    ax_psd = fig.add_subplot(gs[4])

    tau = art["sim/tau"]
    for j, colour in enumerate(("C0", "C3")):
        ax_tau.plot(t, tau[:, j], color=colour, lw=1.0,
                    label=f"τ$_{{{j + 1}1}}$ {_SIDES[j]} (peak |τ| {np.max(np.abs(tau[:, j])):.3g} N m)")
    ax_tau.axhline(0.0, color="0.4", lw=0.6)
    ax_tau.set_ylabel("actuator torque [N m]")
    ax_tau.set_title("(a) actuator torques (perfect joint controller)", loc="left")

    E = art["sim/position_error"]
    e_norm = np.hypot(E[:, 0], E[:, 1])
    scale, unit = _length_unit(e_norm)
    ax_err.plot(t, E[:, 0] * scale, color="C1", lw=0.9, label="x")
    ax_err.plot(t, E[:, 1] * scale, color="C2", lw=0.9, label="y")
    ax_err.plot(t, e_norm * scale, color="k", lw=1.2, label="norm")
    if "direct/X" in art.datasets:  # --direct: the run of the direct model (eq. 2.46) as well
        Ed = art["direct/X"] - art["sim/X_desired"]
        ax_err.plot(t, np.hypot(Ed[:, 0], Ed[:, 1]) * scale, color="tab:red", lw=1.0, ls="--",
                    label="norm, direct model")
    ax_err.axhline(0.0, color="0.4", lw=0.6)
    ax_err.set_ylabel(f"end-effector error [{unit}]")
    ax_err.set_title("(b) end-effector position error, actual − desired (after $t_f$ it holds the static sag)",
                     loc="left")

    _draw_settling(ax_set, art, tf)

    Q = art["sim/q_e"]
    blocks = _elastic_blocks(art)
    qs, qunit = _length_unit(Q[:, [s for _, s in blocks]])
    for k, (name, s) in enumerate(blocks):
        ax_qe.plot(t, Q[:, s] * qs, lw=0.9, color=f"C{k}", label=name)
    ax_qe.axhline(0.0, color="0.4", lw=0.6)
    ax_qe.set_ylabel(f"elastic coordinate [{qunit}]")
    ax_qe.set_title("(d) first elastic coordinate of each link", loc="left")
    ax_qe.set_xlabel("time t [s]")
    ax_qe.set_xlim(float(t[0]), t_end)

    for ax in (ax_tau, ax_err, ax_qe):
        _mark_tf(ax, tf, t_end, label=ax is ax_tau)
        ax.legend(loc="upper right", fontsize=7, ncols=2)

    f, Pq = art["spectrum/f"], art["spectrum/psd_q_e"]
    ax_psd.semilogy(f, Pq, color="k", lw=0.9)
    peaks = [float(p) for p in art.json.get("psd_peaks_hz") or []]
    fmax = min(float(f[-1]), max(300.0, 1.5 * max(peaks, default=0.0)))
    shown = [p for p in peaks if p <= fmax]
    for n, fp in enumerate(shown):
        ax_psd.axvline(fp, color="tab:red", lw=0.7, ls=":", label="resonance peaks (psd_peaks_hz)" if n == 0 else None)
    ax_psd.set_xlim(0.0, fmax)
    ok = Pq[(f > 0) & (f <= fmax)]
    if ok.size and np.max(ok) > 0:
        ax_psd.set_ylim(np.max(ok) * 1e-6, np.max(ok) * 3.0)
    ax_psd.set_xlabel("frequency f [Hz]")
    ax_psd.set_ylabel("PSD of $q_e$ [m²/Hz]")
    if shown:
        ax_psd.legend(loc="upper right", fontsize=7)
    ptxt = ", ".join(f"{p:g}" for p in shown) or "none"
    ax_psd.set_title(f"(e) spectrum of the elastic coordinates (Welch, summed); resonance peaks {ptxt} Hz",
                     loc="left")

    form = art.attrs.get("formulation", "")
    if "direct/X" in art.datasets:
        form += ", with the direct model"
    c = S.case_of(art)
    S.suptitle(fig, f"Simulated cycle ({form}): {_describe(art)}, payload {float(c.get('payload', 0.0)):g} kg, "
                   f"hold {t_end - tf:.3g} s")
    return fig


# ----------------------------------------------------------------------------- shape
@figure_for("shape")
def _draw_shape(art: Artifact) -> Figure:
    """(a) the shaped residual of each shaper against r, over the unshaped base law's residual
    at r = 1 (one reference per shaper); (b) per shaped mode, shaped / unshaped amplitude at
    the same r with the closed form V(r) of one undamped mode; (c) the unshaped base law's
    residual at r."""
    from ..profile import get_shaper, sensitivity

    r = np.asarray(art["sensitivity/ratios"], dtype=float)
    shapers = sorted({k.split("/")[1] for k in art.datasets if k.startswith("sensitivity/") and k.count("/") == 2})
    modes = art.json.get("modes", [])
    fig = Figure(figsize=(9.0, 9.6), layout="constrained")
    ax_t, ax_m, ax_u = fig.subplots(3, 1, sharex=True, height_ratios=[2.0, 2.0, 1.0])
    rr = np.linspace(min(float(r.min()), 0.7), max(float(r.max()), 1.3), 241)
    refs = []
    for i, sname in enumerate(shapers):
        colour = f"C{i}"
        ref = float(art[f"sensitivity/{sname}/reference_residual"])
        refs.append(f"{sname.upper()} {ref * 1e6:.3g} µm")
        ax_t.semilogy(r, art[f"sensitivity/{sname}/relative_residual"], "o-", color=colour, lw=1.4,
                      label=f"{sname.upper()}: total residual")
        M = np.atleast_2d(art[f"sensitivity/{sname}/modal_ratio"])
        for k in (m - 1 for m in modes if m - 1 < M.shape[1]):
            ax_m.semilogy(r, M[:, k], ls=(":", "--", "-.")[k % 3], marker=".", color=colour, lw=1.0,
                          label=f"{sname.upper()}: mode {k + 1}")
        ax_m.semilogy(rr, np.maximum(sensitivity(get_shaper(sname), rr), 1e-4), color=colour, lw=0.6, alpha=0.5,
                      label=f"{sname.upper()}: V(r), one undamped mode")
        # shapers of one duration have (nearly) one base law: distinct line styles keep both visible
        ax_u.plot(r, np.asarray(art[f"sensitivity/{sname}/unshaped_residual"]) * 1e6, color=colour, lw=1.2,
                  ls=("-", "--", ":")[i % 3], marker="os^"[i % 3], ms=(7, 5, 4)[i % 3],
                  label=f"base law of {sname.upper()}")
    for ax in (ax_t, ax_m):
        ax.axhline(1.0, color="0.4", lw=0.8)
        ax.axvline(1.0, color="0.6", lw=0.8, ls=":")
        S.plain_log_ticks(ax)
    ax_t.set_ylabel("shaped residual at r / unshaped at r = 1 [–]")
    ax_t.set_title("(a) residual vibration of the shaped law, over that of its unshaped base law at the design "
                   f"frequencies, r = 1 ({', '.join(refs)}; full elastic simulation)", loc="left", wrap=True)
    ax_t.legend(loc="best", fontsize=7)
    ax_m.set_ylabel("mode amplitude, shaped / unshaped at r [–]")
    ax_m.set_title("(b) amplitude of each shaped mode, shaped over unshaped at the same r, and the closed form",
                   loc="left")
    ax_m.set_ylim(bottom=max(ax_m.get_ylim()[0], 1e-3))
    ax_m.legend(loc="best", fontsize=7, ncols=2)
    ax_u.set_ylabel("unshaped residual [µm]")
    ax_u.set_xlabel("frequency ratio r = f / f$_{design}$ [–] (Young's modulus × r²)")
    ax_u.set_title("(c) residual vibration of the unshaped base law at r", loc="left")
    ax_u.legend(loc="best", fontsize=7)
    S.suptitle(fig, f"Input-shaper sensitivity ({art.attrs.get('space', art.json.get('space', ''))} space): "
                   f"{_describe(art)}")
    return fig


# ----------------------------------------------------------------------------- fecheck
@figure_for("fecheck")
def _draw_fecheck(art: Artifact) -> Figure:
    if "replay/t" in art.datasets:
        return _draw_fecheck_replay(art)
    P, Ff, Fa = art["points/position"], art["points/fe_frequencies"], art["points/amm_frequencies"]
    n, nk = Ff.shape
    fig = Figure(figsize=(4.0 + 2.2 * n, 4.6), layout="constrained")
    axs = np.atleast_1d(fig.subplots(1, n, sharey=True))
    k = np.arange(1, nk + 1)
    for i, ax in enumerate(axs):
        ax.bar(k - 0.2, Ff[i], 0.4, label="finite elements", color="C0")
        ax.bar(k + 0.2, Fa[i], 0.4, label="assumed modes", color="C1")
        ax.set_yscale("log")
        S.plain_log_ticks(ax)
        ax.set_xticks(k)
        ax.set_xlabel("mode number")
        ax.set_title(f"X = ({P[i][0]:.3g}, {P[i][1]:.3g}) m")
    axs[0].set_ylabel("natural frequency [Hz] (log scale)")
    axs[0].legend(loc="upper left", fontsize=7.5)
    S.suptitle(fig, f"Finite elements against assumed modes, tool mass {float(art.summary['payload']):g} kg: case "
                   f"{S.case_of(art).get('name', '?')} (modes sorted by frequency, each model's own)")
    return fig


def _draw_fecheck_replay(art: Artifact) -> Figure:
    t = art["replay/t"]
    i_f = int(art.attrs.get("i_f", len(t) - 1))
    tf, t_end = float(t[i_f]), float(t[-1])
    fig = Figure(figsize=(9.0, 7.6), layout="constrained")
    ax_tau, ax_err = fig.subplots(2, 1, sharex=True)
    for j, colour in enumerate(("C0", "C3")):
        ax_tau.plot(t, art["replay/amm_tau"][:, j], color=colour, lw=1.0, label=f"τ$_{{{j + 1}1}}$ assumed modes")
        ax_tau.plot(t, art["replay/fe_tau"][:, j], color=colour, lw=1.0, ls="--", label=f"τ$_{{{j + 1}1}}$ finite elements")
    ax_tau.set_ylabel("actuator torque [N m]")
    ax_tau.set_title("(a) motor torques that make both models follow the same $q_a(t)$", loc="left")
    Xd = art["replay/X_desired"]
    ea = np.linalg.norm(art["replay/amm_X"] - Xd, axis=1)
    ef = np.linalg.norm(art["replay/fe_X"] - Xd, axis=1)
    scale, unit = _length_unit(np.concatenate([ea, ef]))
    ax_err.plot(t, ea * scale, color="k", lw=1.0, label="assumed modes")
    ax_err.plot(t, ef * scale, color="tab:orange", lw=1.0, ls="--", label="finite elements")
    ax_err.set_ylabel(f"end-effector error |X − X$_d$| [{unit}]")
    ax_err.set_title("(b) end-effector position error", loc="left")
    ax_err.set_xlabel("time t [s]")
    ax_err.set_xlim(float(t[0]), t_end)
    for ax in (ax_tau, ax_err):
        _mark_tf(ax, tf, t_end, label=ax is ax_tau)
        ax.legend(loc="upper right", fontsize=7, ncols=2)
    S.suptitle(fig, f"Finite-element replay of a simulated cycle: {_describe(art)}")
    return fig
