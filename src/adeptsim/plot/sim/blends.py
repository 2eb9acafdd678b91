"""Simulation set 4: the d = e blends against the extended ones for one motion law, their paths,
speed, acceleration and frequency content (thesis figure 4.18)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from .. import style as S
from ..common import cycle_polyline, load_all, public
from . import runs as R
from .spectra import modal_bands, spectrum

# ----------------------------------------------------------------------------- set 4: blend lengths (4.18)
def _path_length(a) -> float:
    i_f = int(a.attrs["i_f"])
    X = a["sim/X_desired"][: i_f + 1]
    return float(np.sum(np.linalg.norm(np.diff(X, axis=0), axis=1)))


@S.styled
def _draw_blends_compare(sim_artifacts, *, law: str | None = "poly7", modal=None, fmax: float = 700.0,
                         figure: str | None = "4.18", title: str | None = None) -> Figure:
    arts = load_all(sim_artifacts, "simulate")
    cases = R.cases_of(arts)
    if law is not None:
        keep = [i for i, c in enumerate(cases) if c["profile"]["law"] == law]
        if not keep:
            raise ValueError(f"no run with profile.law = {law!r} among the {len(arts)} artefacts")
        arts, cases = [arts[i] for i in keep], [cases[i] for i in keep]
    arts, cases = R.draw_order(arts, cases)
    paths, laws = R.path_styles(cases), R.law_styles(cases)
    by_path = len(laws) == 1
    fig = Figure(figsize=(11.0, 9.6), layout="constrained")
    gs = fig.add_gridspec(3, 2, height_ratios=[1.0, 1.05, 1.05])
    ax_g = fig.add_subplot(gs[0, :])
    ax_v = fig.add_subplot(gs[1, 0])
    ax_a = fig.add_subplot(gs[1, 1], sharex=ax_v)
    ax_f = fig.add_subplot(gs[2, :])

    def st_of(c, **kw):
        st = R.run_style(c, paths, laws, **kw)
        if by_path:
            st["color"] = f"C{paths[R.path_key(c)]['order'] % 10}"
            st["lw"] = 1.1
        return st

    sharp = cycle_polyline(cases[0]) * 1e3
    ax_g.plot(sharp[:, 0], sharp[:, 1], color="0.6", ls=(0, (4, 3)), lw=1.0)
    for a in arts:
        t = a["sim/t"]
        ax_v.plot(t, np.linalg.norm(a["sim/V_desired"], axis=1), **S.DESIRED)
        ax_a.plot(t, np.linalg.norm(a["sim/A_desired"], axis=1), **S.DESIRED)
    amax = []
    path_entries = []
    seen = set()
    for a, c in zip(arts, cases):
        st = st_of(c, zorder=3)
        i_f = int(a.attrs["i_f"])
        X = a["sim/X_desired"][: i_f + 1] * 1e3
        if R.path_key(c) not in seen:
            seen.add(R.path_key(c))
            ax_g.plot(X[:, 0], X[:, 1], **st)
            tau = max(a.json["max_torque_nm"])
            path_entries.append((Line2D([], [], color=st["color"], ls=st["linestyle"], lw=1.4),
                                 f"{paths[R.path_key(c)]['label']}: length {_path_length(a) * 1e3:.1f} mm"
                                 + (f", peak torque {tau:.3g} N m" if by_path else "")))
        t = a["sim/t"]
        ax_v.plot(t, np.linalg.norm(a["sim/V_actual"], axis=1), **st)
        acc = np.linalg.norm(a["sim/A_actual"], axis=1)
        ax_a.plot(t, acc, **st)
        amax.append(float(acc.max()))
    vals = spectrum(ax_f, arts, cases, paths, laws, fmax, peaks=2, colour_by_path=by_path)
    extras: list[tuple[Any, str]] = [R.desired_extra(), *R.tf_extras()]
    for k, x0, x1 in modal_bands(modal, fmax):
        colr = S.BAND_COLOURS[k % len(S.BAND_COLOURS)]
        ax_f.axvspan(x0, x1, color=colr, alpha=0.25, lw=0, zorder=0)
        extras.append((Patch(color=colr, alpha=0.35, lw=0), f"$f_{k + 1}$ along the cycle: {x0:.4g}–{x1:.4g} Hz"))
    extras.append((Line2D([], [], ls="none", marker="o", ms=3.5, mfc="none", mec="0.3", mew=0.8),
                   "PSD peaks of each run (JSON, highest 2)"))
    extras.append((Line2D([], [], color="0.6", ls=(0, (4, 3)), lw=1.0), "unblended cycle"))
    for ax in (ax_v, ax_a):
        R.mark_tf(ax, arts)
    ax_g.invert_yaxis()
    ax_g.set_xlabel("x [mm]")
    ax_g.set_ylabel("y [mm]")
    ax_g.set_title("(a) desired paths (robot frame; y axis inverted and stretched: the lift points towards the base)")
    ax_v.set_ylabel("speed ‖Ẋ‖ [m/s]")
    ax_v.set_xlabel("time t [s]")
    ax_v.set_ylim(bottom=0.0)
    R.xlim_t(ax_v, arts)
    ax_v.set_title("(b) speed: actual (coloured) and desired (grey)")
    ax_a.set_ylabel("acceleration ‖Ẍ‖ [m/s²]")
    ax_a.set_xlabel("time t [s]")
    ax_a.set_ylim(0.0, 1.05 * max(amax))
    ax_a.set_title(f"(c) acceleration norm: peaks {min(amax):.3g}–{max(amax):.3g} m/s²")
    S.log_floor(ax_f, vals, decades=7.0)
    ax_f.set_xlim(0.0, fmax)
    ax_f.set_xlabel("frequency f [Hz]")
    ax_f.set_ylabel("PSD of q$_e$ (sum) [µm²/Hz]")
    ax_f.set_title(f"(d) frequency content: Welch PSD of the elastic coordinates, 0–{fmax:g} Hz")
    if by_path:
        cols = [("path (colour and line style)", path_entries), ("marks", extras)]
    else:
        cols = R.key_columns(cases, extras)
    R.legend_below(fig, cols)
    sub = f"{S.law_label(cases[0])}, " if by_path else ""
    S.suptitle(fig, title or S.thesis_title(f"Varying blend lengths: {sub}{R.conditions(cases)}; path, velocity and "
                                   "frequency behaviour", figure))
    return fig


@public(_draw_blends_compare, 1)
def fig_sim_blends_compare(sim_artifacts, out, *, law: str | None = "poly7", modal=None, fmax: float = 700.0,
                           figure: str | None = "4.18", title: str | None = None) -> Path:
    """Set 4 (thesis figure 4.18): the d = e = 25 mm Lamé and clothoid blends against the
    extended ones (Lamé e = 175 mm, clothoid e = 44 mm) for one motion law (``law``, default
    poly7; ``None`` keeps every run): (a) the desired paths [mm] with their lengths, (b) speed
    [m/s] and (c) acceleration norm [m/s²] against time, actual over desired, (d) PSD of q_e
    [µm²/Hz] up to ``fmax``; ``modal``: ``modal --along`` artefacts to shade f1, f2."""
