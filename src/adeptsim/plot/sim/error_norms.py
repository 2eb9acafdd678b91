"""Norms of the task-space errors of the superposed runs of a simulation set, with the hold
window's vibration about the static equilibrium and the settle band (thesis figures 4.8, 4.15)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from .. import style as S
from ..common import public
from . import runs as R

# ----------------------------------------------------------------------------- error norms (4.8, 4.15)
_ERROR_FIG = {1: "4.8", 2: "4.15"}


@S.styled
def _draw_error_norms(sim_artifacts, *, figure: str | None = None, title: str | None = None) -> Figure:
    arts, cases, paths, laws = R.load_runs(sim_artifacts)
    figure = R.auto_figure(cases, _ERROR_FIG) if figure is None else figure
    fig = Figure(figsize=(11.0, 7.8), layout="constrained")
    axs = fig.subplots(2, 2)
    ax_p, ax_s, ax_v, ax_a = axs[0, 0], axs[0, 1], axs[1, 0], axs[1, 1]
    ax_v.sharex(ax_p)
    ax_a.sharex(ax_p)
    ep = [np.linalg.norm(a["sim/position_error"], axis=1) for a in arts]
    dev = [np.linalg.norm(a["sim/X_actual"] - a["sim/X_static"][None, :], axis=1) for a in arts]
    after = [a["sim/t"] > R.tf_of(a) for a in arts]
    s, unit = S.length_unit(max(max(float(e.max()) for e in ep), max(float(d[m].max()) for d, m in zip(dev, after))))
    vals = {"p": [], "s": [], "v": [], "a": []}
    for a, c, e, d, m in zip(arts, cases, ep, dev, after):
        st = R.run_style(c, paths, laws, zorder=3)
        t = a["sim/t"]
        ax_p.semilogy(t, e * s, **st)
        ax_s.semilogy((t[m] - R.tf_of(a)) * 1e3, d[m] * s, **st)
        ev = np.linalg.norm(a["sim/velocity_error"], axis=1) * 1e3
        ea = np.linalg.norm(a["sim/accel_error"], axis=1)
        ax_v.semilogy(t, ev, **st)
        ax_a.semilogy(t, ea, **st)
        vals["p"].append(e * s)
        vals["s"].append(d[m] * s)
        vals["v"].append(ev)
        vals["a"].append(ea)
    extras: list[tuple[Any, str]] = list(R.tf_extras())
    sags = sorted({round(float(a.json.get("static_offset_m", np.nan)), 9) for a in arts})
    for k, sag in enumerate(x for x in sags if np.isfinite(x) and x > 0):
        ax_p.axhline(sag * s, color="0.25", ls=(0, (6, 2, 1, 2)), lw=1.0, zorder=4)
        if k == 0:
            extras.append((Line2D([], [], color="0.25", ls=(0, (6, 2, 1, 2)), lw=1.0),
                           "static sag at the place point |X$_{static}$ − X$_{place}$| "
                           f"({', '.join(f'{x * s:.3g}' for x in sags)} {unit})"))
    bands = sorted({float(c["simulation"]["settle_band"]) for c in cases
                    if isinstance(c.get("simulation"), dict) and c["simulation"].get("settle_band") is not None})
    for k, b in enumerate(bands):  # shaded below the band, so that no law colour is mistaken for it
        ax_s.axhspan(b * s * 1e-9, b * s, **S.SETTLE_SPAN)  # log axis: from far below the floor
        ax_s.axhline(b * s, color="indigo", lw=1.1, zorder=4)
        if k == 0:
            extras.append((Patch(facecolor=(0.58, 0.4, 0.74, 0.3), edgecolor="indigo", lw=1.1),
                           "settle band ‖X − X$_{static}$‖ ≤ "
                           f"{', '.join(f'{x * s:.3g}' for x in bands)} {unit}"))
    for ax in (ax_p, ax_v, ax_a):
        R.mark_tf(ax, arts)
    S.log_floor(ax_p, vals["p"], 3.5)
    S.log_floor(ax_s, vals["s"] + [np.array([b * s for b in bands])], 3.0)
    S.log_floor(ax_v, vals["v"], 4.0)
    S.log_floor(ax_a, vals["a"], 4.0)
    ax_p.set_ylabel(f"‖X$_{{actual}}$ − X$_{{desired}}$‖ [{unit}]")
    ax_s.set_ylabel(f"‖X$_{{actual}}$ − X$_{{static}}$‖ [{unit}]")
    ax_v.set_ylabel("‖Ẋ$_{actual}$ − Ẋ$_{desired}$‖ [mm/s]")
    ax_a.set_ylabel("‖Ẍ$_{actual}$ − Ẍ$_{desired}$‖ [m/s²]")
    for ax in (ax_p, ax_v, ax_a):
        ax.set_xlabel("time t [s]")
    R.xlim_t(ax_p, arts)
    ax_s.set_xlabel("time after $t_f$, t − $t_f$ [ms]")
    ax_s.set_xlim(0.0, max(float(a["sim/t"][-1]) - R.tf_of(a) for a in arts) * 1e3)
    ax_p.set_title("(a) position error norm (after $t_f$ it includes the static sag)")
    st_txt = []
    for a in arts:
        v = a.json.get("settling_time_s")
        st_txt.append("∞" if v is None or not np.isfinite(float(v)) else f"{float(v) * 1e3:.3g} ms")
    n_inf = sum(x == "∞" for x in st_txt)
    undamped = all(float((c.get("simulation") or {}).get("damping_ratio", 0.0)) == 0.0 for c in cases)
    settle_note = ""
    if n_inf:
        settle_note = (f"{n_inf} of {len(arts)} runs not settled within the window"
                       + (", no damping" if undamped else ""))
    ax_s.set_title(f"(b) hold window: vibration about the static equilibrium\n({settle_note})"
                   if settle_note else "(b) hold window: vibration about the static equilibrium")
    ax_v.set_title("(c) velocity error norm")
    ax_a.set_title("(d) acceleration error norm")
    R.legend_below(fig, R.key_columns(cases, extras))
    S.suptitle(fig, title or S.thesis_title(f"Error norms in the task space, {R.conditions(cases)}", figure))
    return fig


@public(_draw_error_norms, 1)
def fig_sim_error_norms(sim_artifacts, out, *, figure: str | None = None, title: str | None = None) -> Path:
    """Norms of the task-space errors against time, log scales: (a) position [µm] with the static
    sag at the place point, (b) the hold window's vibration about the static equilibrium
    ‖X − X_static‖ [µm] with ``simulation.settle_band`` (the settling-time criterion), (c)
    velocity [mm/s], (d) acceleration [m/s²] (thesis figures 4.8 set 1, 4.15 set 2)."""
