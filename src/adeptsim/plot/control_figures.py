"""Figures of the closed-loop stages for ``adeptsim plot``: ``loop`` (the Bode diagram of each
motor's loop gain with its crossovers and margins, and the step response) and ``track`` (the
tracking error per motor and the end-effector error against the perfect controller's, with the
settling band); registered in :data:`adeptsim.plot.artifact_figures.ARTIFACT_FIGURES` when
:mod:`adeptsim.plot.artifact_figures` is imported (same conventions as there)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ..artifacts import Artifact
from . import style as S
from .artifact_figures import _SIDES, _length_unit, _mark_tf, figure_for

_MOTOR_COLOURS = ("C0", "C3")


def _controller_label(art: Artifact) -> str:
    c = S.case_of(art).get("control") or {}
    kind = c.get("type", "?")
    gains = (f"{float(c['bandwidth_hz']):g} Hz, ζ = {float(c.get('damping_ratio', 0.7)):g}"
             if c.get("bandwidth_hz") is not None else f"kp = {c.get('kp')}, kd = {c.get('kd')}")
    rate = art.json.get("servo_rate_hz")
    jr = c.get("rotor_inertia", [0, 0])
    return (f"{kind} {gains}, servo {float(rate):g} Hz, delay {int(c.get('delay_samples', 0))}, "
            f"rotor {float(jr[0]):g}/{float(jr[1]):g} kg m²")


# ----------------------------------------------------------------------------- loop
@figure_for("loop")
def _draw_loop(art: Artifact, pose: int = 0) -> Figure:
    f = art["bode/f"]
    mag = art["bode/magnitude_db"][pose]
    ph = art["bode/phase_deg"][pose]
    gm = art["margins/gain_margin_db"][pose]
    pm = art["margins/phase_margin_deg"][pose]
    wg = art["margins/gain_crossover_hz"][pose]
    wp = art["margins/phase_crossover_hz"][pose]
    fig = Figure(figsize=(9.0, 9.5), layout="constrained")
    gs = fig.add_gridspec(3, 2, height_ratios=[1.0, 1.0, 0.9])
    ax_m = fig.add_subplot(gs[0, :])
    ax_p = fig.add_subplot(gs[1, :], sharex=ax_m)
    ax_sq = fig.add_subplot(gs[2, 0])
    ax_sx = fig.add_subplot(gs[2, 1])
    for i, col in enumerate(_MOTOR_COLOURS):
        # the phase referred to -180 deg at the nearest odd multiple, so the crossover reads on one axis
        ax_m.semilogx(f, mag[i], color=col, lw=1.0, label=f"$L_{i + 1}$ {_SIDES[i]} motor")
        ax_p.semilogx(f, ph[i], color=col, lw=1.0, label=f"$L_{i + 1}$ {_SIDES[i]} motor")
        if np.isfinite(wg[i]) and wg[i] > 0:
            ax_m.axvline(wg[i], color=col, lw=0.7, ls=":")
            ax_p.axvline(wg[i], color=col, lw=0.7, ls=":")
            p_at = float(np.interp(np.log(wg[i]), np.log(f), ph[i]))
            ref = -180.0 + 360.0 * np.round((p_at + 180.0) / 360.0 - pm[i] / 360.0) if np.isfinite(pm[i]) else -180.0
            ax_p.annotate("", xy=(wg[i], p_at), xytext=(wg[i], ref),
                          arrowprops={"arrowstyle": "<->", "color": col, "lw": 1.0})
        if np.isfinite(wp[i]) and wp[i] > 0:
            m_at = float(np.interp(np.log(wp[i]), np.log(f), mag[i]))
            ax_m.annotate("", xy=(wp[i], m_at), xytext=(wp[i], 0.0),
                          arrowprops={"arrowstyle": "<->", "color": col, "lw": 1.0})
    ax_m.axhline(0.0, color="k", lw=0.8, label="0 dB")

    def fmt(x, unit, at):
        return "none" if not np.isfinite(x) else f"{x:.3g}{unit}" + (f" at {at:.4g} Hz" if np.isfinite(at) else "")

    lines = [f"{_SIDES[i]}: GM {fmt(gm[i], ' dB', wp[i])}, PM {fmt(pm[i], '°', wg[i])}" for i in range(2)]
    ax_p.text(0.99, 0.97, "margins (arrows)\n" + "\n".join(lines), transform=ax_p.transAxes, ha="right",
              va="top", fontsize=8, bbox={"boxstyle": "round", "fc": "white", "ec": "0.7", "alpha": 0.9})
    lo = max(float(np.nanmin(mag)), float(np.nanmax(mag)) - 160.0)
    ax_m.set_ylim(lo - 5.0, float(np.nanmax(mag)) + 10.0)
    ax_m.set_ylabel("|L| [dB]")
    stable = bool(art["poles/stable"][pose])
    rho = float(art["poles/spectral_radius"][pose])
    ax_m.set_title(f"(a) loop gain per motor (other loop closed), magnitude; closed-loop poles: "
                   f"{'stable' if stable else 'UNSTABLE'}, max |z| = {rho:.5g}", loc="left")
    ax_m.legend(loc="lower left")
    for k in range(int(np.floor(np.nanmin(ph) / 360.0)), int(np.ceil(np.nanmax(ph) / 360.0)) + 1):
        y = -180.0 + 360.0 * k
        if np.nanmin(ph) - 30 <= y <= np.nanmax(ph) + 30:
            ax_p.axhline(y, color="k", lw=0.8, ls="--", label="−180° (mod 360°)" if k == 0 else None)
    ax_p.set_ylabel("phase of L [deg]")
    ax_p.set_xlabel("frequency [Hz]")
    ax_p.set_title("(b) phase; crossovers dotted, margins arrowed (stability is the poles' verdict)", loc="left")
    ax_p.legend(loc="lower left")
    ax_p.set_xlim(float(f[0]), float(f[-1]))

    t = art["step/t"]
    q = art["step/q_a"][pose]     # (motor stepped, t, joint)
    X = art["step/X"][pose]
    amp = float(art.attrs.get("step_amplitude_rad", 1.0))
    # an unstable loop's response grows without bound: |response| on a log axis, up to 1e12 step heights
    grows = not bool(np.all(np.abs(np.nan_to_num(q, nan=np.inf)) <= 5.0 * amp))
    if grows:
        bad = ~(np.abs(np.nan_to_num(q, nan=np.inf)) <= 1e12 * amp).all(axis=(0, 2))
        k_end = int(np.argmax(bad)) if bad.any() else t.size
        t, q, X = t[:k_end], np.abs(q[:, :k_end]), X[:, :k_end]
    for i, col in enumerate(_MOTOR_COLOURS):
        ax_sq.plot(t * 1e3, q[i, :, i] / amp, color=col, lw=1.0, label=f"q{i + 1}1 after a step of motor {i + 1}")
        ax_sq.plot(t * 1e3, q[i, :, 1 - i] / amp, color=col, lw=0.8, ls="--",
                   label=f"q{2 - i}1 (coupling)")
    ax_sq.axhline(1.0, color="0.4", lw=0.6)
    ax_sq.set_xlabel("time after the step [ms]")
    ax_sq.set_ylabel("|joint angle| / step [1]" if grows else "joint angle / step [1]")
    if grows:
        ax_sq.set_yscale("log")
    ax_sq.set_title(f"(c) joint step response ({amp:g} rad)" + (": UNSTABLE, grows" if grows else ""),
                    loc="left")
    ax_sq.legend(loc="best", fontsize=7)
    nx = np.hypot(X[..., 0], X[..., 1])
    scale, unit = _length_unit(nx)
    for i, col in enumerate(_MOTOR_COLOURS):
        ax_sx.plot(t * 1e3, nx[i] * scale, color=col, lw=1.0, label=f"|ΔX|, step of motor {i + 1}")
    ax_sx.set_xlabel("time after the step [ms]")
    ax_sx.set_ylabel(f"end-effector displacement [{unit}]")
    if grows:
        ax_sx.set_yscale("log")
    ax_sx.set_title("(d) end-effector step response", loc="left")
    ax_sx.legend(loc="best", fontsize=7)
    Xp = art["poses/X"][pose]
    S.suptitle(fig, f"Sampled joint loop at ({Xp[0] * 1e3:.0f}, {Xp[1] * 1e3:.0f}) mm: {_controller_label(art)}; "
                    f"case {S.case_of(art).get('name', '?')}")
    return fig


# ----------------------------------------------------------------------------- track
@figure_for("track")
def _draw_track(art: Artifact) -> Figure:
    t = art["track/t"]
    tf = float(art.attrs.get("cycle_time_s", S.case_of(art)["profile"]["cycle_time"]))
    stable = bool(art.json.get("stable", True))
    tp = art["perfect/t"]
    t_end = float(tp[-1])
    fig = Figure(figsize=(9.0, 10.5), layout="constrained")
    ax_e = fig.add_subplot(3, 1, 1)
    ax_x = fig.add_subplot(3, 1, 2, sharex=ax_e)
    ax_h = fig.add_subplot(3, 1, 3)
    E = art["track/tracking_error"]
    big = float(np.nanmax(np.abs(E))) if E.size else 0.0
    sc, un = (1e6, "µrad") if big < 2e-3 else (1e3, "mrad")
    for i, col in enumerate(_MOTOR_COLOURS):
        ax_e.plot(t, E[:, i] * sc, color=col, lw=0.9,
                  label=f"motor {i + 1} ({_SIDES[i]}), max {np.nanmax(np.abs(E[:, i])) * sc:.3g} {un}")
    ax_e.axhline(0.0, color="0.4", lw=0.6)
    _mark_tf(ax_e, tf, t_end)
    ax_e.set_ylabel(f"tracking error q_ref − q_a [{un}]")
    sat = art.json.get("saturated_fraction")
    stxt = "" if not sat or not any(sat) else f"; saturated {100 * max(sat):.2g} % of the nodes"
    ax_e.set_title(f"(a) joint tracking error{stxt}" + ("" if stable else
                   f"; DIVERGED at t = {float(t[-1]):.4g} s"), loc="left")
    ax_e.legend(loc="best")

    Xp, Xd = art["perfect/X"], art["perfect/X_desired"]
    Et = art["track/position_error"]
    n_p, n_t = np.linalg.norm(Xp - Xd, axis=1), np.linalg.norm(Et, axis=1)
    scale, unit = _length_unit(np.concatenate([n_p, n_t]))
    ax_x.plot(tp, n_p * scale, color="0.45", lw=2.2, alpha=0.6, label="perfect controller (simulate)")
    ax_x.plot(t, n_t * scale, color="k", lw=1.0, label="closed loop (track)")
    _mark_tf(ax_x, tf, t_end, label=False)
    ax_x.set_ylabel(f"|X − X_desired| [{unit}]")
    ax_x.set_title("(b) end-effector position error, actual − desired", loc="left")
    ax_x.legend(loc="best")

    Xs = art["track/X_static"]
    hold_p, hold_t = tp >= tf, t >= tf
    d_p = np.linalg.norm(Xp[hold_p] - Xs, axis=1)
    d_t = np.linalg.norm(art["track/X"][hold_t] - Xs, axis=1)
    band = S.case_of(art).get("simulation", {}).get("settle_band")
    s2, u2 = _length_unit(np.concatenate([d_p, d_t, [float(band or 0.0)]]))
    ax_h.plot((tp[hold_p] - tf) * 1e3, d_p * s2, color="0.45", lw=2.2, alpha=0.6, label="perfect controller")
    if d_t.size:
        ax_h.plot((t[hold_t] - tf) * 1e3, d_t * s2, color="k", lw=1.0, label="closed loop")
    if band is not None:
        ax_h.axhspan(0.0, float(band) * s2, **S.SETTLE_SPAN, label=f"settling band {float(band) * s2:.3g} {u2}")
    st, sp = art.json.get("settling_time_s"), art.json.get("perfect_settling_time_s")
    rv, rp = art.json.get("residual_vibration_m"), art.json.get("perfect_residual_vibration_m")
    for x, col in ((sp, "0.45"), (st, "k")):
        if x is not None:
            ax_h.axvline(x * 1e3, color=col, lw=0.8, ls=":")

    def ms(x):
        return "not settled" if x is None else f"settled after {x * 1e3:.3g} ms"

    def um(x):
        return "n/a" if x is None else f"{x * 1e6:.3g} µm"

    ax_h.set_xlabel("time after $t_f$ [ms]")
    ax_h.set_ylabel(f"|X − X_static| [{u2}]")
    closed = (f"closed loop {ms(st)}, residual vibration {um(rv)}" if stable
              else "the closed loop diverged before $t_f$")
    ax_h.set_title(f"(c) hold at the place point: {closed};\n     perfect controller {ms(sp)}, residual "
                   f"vibration {um(rp)} (dotted: the settling times)", loc="left")
    ax_h.set_ylim(bottom=0.0)
    ax_h.legend(loc="best")
    ax_e.set_xlim(float(tp[0]), t_end)
    S.suptitle(fig, f"Closed-loop tracking, case {S.case_of(art).get('name', '?')}: {_controller_label(art)}, "
                    f"feedforward {art.json.get('feedforward', '?')}")
    return fig
