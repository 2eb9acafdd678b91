"""Thesis figures of the path and of the motion laws on it (chapter 3): corner blends
(figures 3.5, 3.6), motion laws (3.7) and task-space trajectories (3.8-3.10), drawn from
``path`` and ``profile`` artefacts.

Conventions of :mod:`.common`; legend labels default to what differs among the artefacts'
resolved cases (``case_yaml``).  Units on the axes are those of the stored datasets, rescaled
where a plot reads better (mm for blends).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.patches
import numpy as np
from matplotlib.figure import Figure

from . import style as S
from .common import cycle_polyline, labels_for, load_all, public

__all__ = ["fig_blends", "fig_profiles", "fig_task_space"]


# ----------------------------------------------------------------------------- chapter 3: paths
@S.styled
def _draw_blends(path_artifacts, labels=None, *, figure: str | None = None, title: str | None = None) -> Figure:
    arts = load_all(path_artifacts, "path")
    cases = [S.case_of(a) for a in arts]
    groups = S.varying(cases)
    names = labels_for(arts, labels, groups=[g for g in groups if g in ("blend", "rays")] or None)
    extended = any(float(c["path"]["blend"]["d"]) != float(c["path"]["blend"]["e"]) for c in cases)
    if figure is None:
        figure = "3.6" if extended else "3.5"
    corner = cycle_polyline(cases[0])[1]
    d_max = max(float(c["path"]["blend"]["d"]) for c in cases)
    e_max = max(float(c["path"]["blend"]["e"]) for c in cases)

    zu = (-0.15 * e_max * 1e3 - 2.0, e_max * 1e3 * 1.15 + 3.0)
    zv = (-0.15 * d_max * 1e3 - 2.0, d_max * 1e3 * 1.12 + 2.0)
    # size panel (b) to its equal-aspect zoom window, so that it fills its cell
    h_b = 4.3
    w_b = float(np.clip(h_b * (zu[1] - zu[0]) / (zv[1] - zv[0]), 3.6, 7.5))
    w_c = 4.0
    fig = Figure(figsize=(max(9.0, w_b + w_c + 0.9), h_b + 3.1), layout="constrained")
    gs = fig.add_gridspec(2, 2, height_ratios=[1.0, 2.6], width_ratios=[w_b, w_c])
    ax_all = fig.add_subplot(gs[0, :])
    ax_z = fig.add_subplot(gs[1, 0])
    ax_k = fig.add_subplot(gs[1, 1])

    sharp = cycle_polyline(cases[0]) * 1e3
    ax_all.plot(sharp[:, 0], sharp[:, 1], color="0.6", ls=(0, (4, 3)), lw=1.0, label="unblended cycle")
    ax_z.plot([0.0, 0.0, zu[1]], [zv[1], 0.0, 0.0], color="0.6", ls=(0, (4, 3)), lw=1.0,
              label="sharp corner")
    for i, (a, c, name) in enumerate(zip(arts, cases, names)):
        st = S.style_for(cases, i, ["blend"] if len({x["path"]["blend"]["type"] for x in cases}) > 1 else [])
        st.setdefault("linestyle", "-")
        pos = a["path/position"]
        lb = float(a.summary["blend_length"])
        lab = f"{name}: blend {lb * 1e3:.3f} mm" if lb > 0 else name
        ax_all.plot(pos[:, 0] * 1e3, pos[:, 1] * 1e3, label=lab, **st)
        u = (pos[:, 0] - corner[0]) * 1e3
        v = (pos[:, 1] - corner[1]) * 1e3
        ax_z.plot(u, v, label=lab, **st)
        b = c["path"]["blend"]
        if b["type"] != "sharp":  # the blend's end points on the two rays
            d, e = float(b["d"]) * 1e3, float(b["e"]) * 1e3
            ax_z.plot([0.0, e], [d, 0.0], ls="none", marker="o", ms=4.5, mfc="none", mec="k", mew=0.8, zorder=5)
        sig = a["path/sigma"]
        s0 = float(c["path"]["lift"]) - (float(b["d"]) if b["type"] != "sharp" else 0.0)
        ax_k.plot((sig - s0) * 1e3, a["path/curvature"], label=lab, **st)
    lo, hi = zu
    ax_all.add_patch(matplotlib.patches.Rectangle(
        (corner[0] * 1e3 + lo, corner[1] * 1e3 + zv[0]), hi - lo, zv[1] - zv[0],
        fill=False, ec="k", lw=0.8, ls="-", zorder=5))
    ax_all.annotate("zoom (b)", (corner[0] * 1e3 + hi, corner[1] * 1e3 + zv[1]), xytext=(4, -2),
                    textcoords="offset points", fontsize=8, va="top")
    ax_all.set_aspect("equal")
    ax_all.set_xlabel("x [mm]")
    ax_all.set_ylabel("y [mm]")
    ax_all.set_title("(a) one-way Adept cycle, robot frame (base at y = 0, lift towards the base)")
    ax_all.margins(x=0.02, y=0.25)

    ax_z.set_xlim(*zu)
    ax_z.set_ylim(*zv)
    ax_z.set_aspect("equal")
    ax_z.set_xlabel("x − x$_c$ [mm] (along the traverse)")
    ax_z.set_ylabel("y − y$_c$ [mm] (along the lift)")
    ax_z.set_title("(b) first corner, origin at the sharp corner; ○ ends of the blend")
    ax_z.annotate("d", (0.0, d_max * 1e3 / 2), xytext=(-10, 0), textcoords="offset points",
                  ha="right", va="center", fontsize=9, style="italic")
    ax_z.annotate("e", (e_max * 1e3 / 2, 0.0), xytext=(0, -10), textcoords="offset points",
                  ha="center", va="top", fontsize=9, style="italic")
    ax_z.legend(loc="upper right")

    lmax = max(float(a.summary["blend_length"]) for a in arts) * 1e3
    ax_k.set_xlim(-0.1 * lmax - 1.0, 1.1 * lmax + 1.0)
    ax_k.set_xlabel("arc length from the start of the blend [mm]")
    ax_k.set_ylabel("curvature κ [1/m]")
    ax_k.set_title("(c) curvature through the first corner (lines as in (b))")
    what = "Extended corner blends" if extended else "Corner blends of the Adept cycle"
    S.suptitle(fig, title or S.thesis_title(what, figure))
    return fig


@public(_draw_blends, 1)
def fig_blends(path_artifacts, out, labels=None, *, figure: str | None = None, title: str | None = None) -> Path:
    """Overlay of corner blends (thesis figures 3.5 and 3.6).

    ``path_artifacts``: ``path`` artefacts, e.g. Lamé, clothoid and polar at d = e = 25 mm
    (figure 3.5) or the extended Lamé / clothoid with e = 44.5 mm (figure 3.6; chosen
    automatically when some d != e).  Panels: (a) the whole cycle [mm], (b) zoom on the first
    corner with equal aspect [mm], (c) curvature [1/m] against arc length [mm] through it.
    """


# ----------------------------------------------------------------------------- chapter 3: laws
def _laws_note(arts) -> str:
    tfs = sorted({float(S.case_of(a)["profile"]["cycle_time"]) for a in arts})
    return ", ".join(f"{t:g}" for t in tfs)


@S.styled
def _draw_profiles(profile_artifacts, labels=None, *, figure: str | None = "3.7", title: str | None = None) -> Figure:
    arts = load_all(profile_artifacts, "profile")
    cases = [S.case_of(a) for a in arts]
    groups = S.varying(cases)
    names = labels_for(arts, labels, groups=[g for g in groups if g == "law"] or None, default=("law",))
    fig = Figure(figsize=(7.5, 7.6), layout="constrained")
    axs = fig.subplots(3, 1, sharex=True)
    for i, (a, c, name) in enumerate(zip(arts, cases, names)):
        st = S.style_for(cases, i, ["law"])
        tf = float(a.summary["cycle_time"])
        Lt = float(a.summary["total_length"])
        eta = a["trajectory/eta"]
        axs[0].plot(eta, a["trajectory/sigma"] / Lt, label=name, **st)
        axs[1].plot(eta, a["trajectory/sigma_dot"] * tf / Lt, label=name, **st)
        axs[2].plot(eta, a["trajectory/sigma_ddot"] * tf**2 / Lt, label=name, **st)
    axs[0].set_ylabel("s [–]")
    axs[1].set_ylabel("s′ = ds/dη [–]")
    axs[2].set_ylabel("s″ = d²s/dη² [–]")
    axs[2].set_xlabel("normalised time η = t / $t_f$ [–]")
    axs[2].axhline(0.0, color="0.5", lw=0.6)
    axs[0].set_title("(a) position")
    axs[1].set_title("(b) velocity")
    axs[2].set_title("(c) acceleration (jumps of the trapezoidal and bang-bang laws drawn as vertical edges)")
    axs[0].legend(loc="upper left")
    axs[2].set_xlim(0.0, 1.0)
    S.suptitle(fig, title or S.thesis_title(f"Motion laws, $t_f$ = {_laws_note(arts)} s", figure))
    return fig


@public(_draw_profiles, 1)
def fig_profiles(profile_artifacts, out, labels=None, *, figure: str | None = "3.7", title: str | None = None) -> Path:
    """Motion laws s, s' = ds/deta and s'' = d2s/deta2 against eta (thesis figure 3.7).

    Computed from the ``profile`` artefacts as sigma / L, sigma_dot t_f / L and
    sigma_ddot t_f^2 / L (dimensionless), one curve per law."""


_TASK_FIGURES = {"lame": "3.8", "clothoid": "3.9", "polar": "3.10"}


@S.styled
def _draw_task_space(profile_artifacts, labels=None, *, figure: str | None = None, title: str | None = None) -> Figure:
    arts = load_all(profile_artifacts, "profile")
    cases = [S.case_of(a) for a in arts]
    groups = S.varying(cases) or ["law"]
    names = labels_for(arts, labels, default=("law",))
    if figure is None and len({c["path"]["blend"]["type"] for c in cases}) == 1:
        figure = S.blend_figure(cases[0], _TASK_FIGURES)
    fig = Figure(figsize=(8.0, 6.4), layout="constrained")
    ax_v, ax_a = fig.subplots(2, 1, sharex=True)
    for i, (a, name) in enumerate(zip(arts, names)):
        st = S.style_for(cases, i, groups)
        t = a["trajectory/t"]
        vmax, amax = float(a.summary["max_speed"]), float(a.summary["max_accel"])
        ax_v.plot(t, a["trajectory/speed"], label=f"{name} (peak {vmax:.4g} m/s)", **st)
        ax_a.plot(t, a["trajectory/accel_norm"], label=f"{name} (peak {amax:.4g} m/s²)", **st)
        ax_v.plot([float(a.summary["t_max_speed"])], [vmax], ls="none", marker="o", ms=3.5, color=st["color"])
        ax_a.plot([float(a.summary["t_max_accel"])], [amax], ls="none", marker="o", ms=3.5, color=st["color"])
    ax_v.set_ylabel("speed ‖Ẋ‖ [m/s]")
    ax_a.set_ylabel("acceleration ‖Ẍ‖ [m/s²]")
    ax_a.set_xlabel("time t [s]")
    ax_v.set_title("(a) speed σ̇; ● analytic peak")
    ax_a.set_title("(b) acceleration norm √(σ̈² + (κ σ̇²)²); the spikes are the corner blends")
    ax_v.legend(loc="lower center", fontsize=7.5)
    ax_a.legend(loc="upper center", fontsize=7.5, ncol=2)
    ax_a.set_ylim(0.0, 1.3 * max(float(a.summary["max_accel"]) for a in arts))
    ax_v.set_ylim(bottom=0.0)
    ax_a.set_xlim(float(min(a["trajectory/t"][0] for a in arts)), float(max(a["trajectory/t"][-1] for a in arts)))
    S.suptitle(fig, title or S.thesis_title(f"Task-space trajectories on the {S.common_path(cases)} path", figure))
    return fig


@public(_draw_task_space, 1)
def fig_task_space(profile_artifacts, out, labels=None, *, figure: str | None = None, title: str | None = None) -> Path:
    """Speed [m/s] and acceleration norm [m/s^2] against time [s] for the motion laws on one
    path (thesis figures 3.8 Lamé, 3.9 clothoid, 3.10 polar; chosen from the blend type)."""
