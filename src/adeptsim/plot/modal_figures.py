"""Thesis figures of the natural frequencies: maps over the workspace (chapter 2: figures
2.10-2.12), the effect of the tool mass (2.13), from ``modal --grid`` artefacts, and the
frequencies along the cycle (chapter 4: figures 4.2, 4.9), from ``modal --along`` artefacts
(conventions of :mod:`.common`).  :func:`draw_map` and :func:`robot_marks` also draw the maps
of ``adeptsim plot``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np
from matplotlib.figure import Figure

from . import style as S
from .common import cycle_polyline, labels_for, load, load_all, public, save

__all__ = ["fig_frequency_map", "fig_payload", "fig_frequencies_along", "draw_map", "robot_marks"]


_MAP_FIGURES = {0: "2.10", 1: "2.11", 2: "2.12"}


def robot_marks(ax, case: dict, legend: bool = True, cycle: bool = True):
    a = float(case.get("robot", {}).get("base_offset", 0.1))
    ax.plot([-a, a], [0.0, 0.0], ls="none", marker="^", ms=7, mfc="white", mec="k", mew=1.2,
            label=f"base joints (x = ±{a:g} m)" if legend else None, zorder=6, clip_on=False)
    if cycle and "path" in case:
        p = cycle_polyline(case)
        ax.plot(p[:, 0], p[:, 1], color="w", lw=2.6, zorder=6, solid_capstyle="round")
        ax.plot(p[:, 0], p[:, 1], color="crimson", lw=1.2, zorder=7,
                label="Adept cycle of the case" if legend else None)


def _map_levels(F: np.ndarray, n: int = 21) -> np.ndarray:
    lo, hi = np.nanpercentile(F, [0.5, 99.5])
    from matplotlib.ticker import MaxNLocator

    lev = MaxNLocator(nbins=n, steps=[1, 2, 2.5, 5, 10]).tick_values(lo, hi)
    return lev


def draw_map(fig, ax, art, mode, levels=None, colorbar="vertical", legend=True, cb_label=None, n_lines=6):
    x, y = art["grid/x"], art["grid/y"]
    F = np.asarray(art["grid/frequencies"][..., mode], dtype=float)
    lev = _map_levels(F) if levels is None else levels
    cs = ax.contourf(x, y, F, levels=lev, extend="both")
    major = lev[1:-1:max(1, len(lev) // n_lines)]
    cl = ax.contour(x, y, F, levels=major, colors="k", linewidths=0.5, alpha=0.6)
    ax.clabel(cl, fmt="%g", fontsize=6.5, inline=True)
    robot_marks(ax, S.case_of(art), legend=legend)
    ok = np.isfinite(F)
    xs = x[np.any(ok, axis=0)]
    ax.set_xlim(float(xs.min()) - 0.02, float(xs.max()) + 0.02)
    ax.set_ylim(-0.03, float(y[np.any(ok, axis=1)].max()) + 0.02)
    ax.set_aspect("equal")
    ax.grid(False)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if colorbar:
        cb = fig.colorbar(cs, ax=ax, orientation=colorbar, shrink=0.9 if colorbar == "vertical" else 0.95,
                          aspect=30)
        cb.set_label(cb_label or f"$f_{mode + 1}$ [Hz]")
    return cs


@S.styled
def _draw_frequency_map(modal_grid_artifact, mode: int = 0, *, figure: str | None = None,
                        title: str | None = None) -> Figure:
    art = load(modal_grid_artifact, "modal")
    if "grid/frequencies" not in art.datasets:
        raise ValueError(f"{art.path}: not a workspace-grid modal artefact (run `adeptsim modal CASE --grid N`)")
    nk = art["grid/frequencies"].shape[-1]
    if not 0 <= mode < nk:
        raise ValueError(f"mode {mode} out of range 0..{nk - 1}")
    figure = _MAP_FIGURES.get(mode) if figure is None else figure
    m = float(art.summary.get("payload", 0.0))
    fig = Figure(figsize=(8.2, 5.4), layout="constrained")
    ax = fig.add_subplot()
    draw_map(fig, ax, art, mode)
    F = art["grid/frequencies"][..., mode]
    n = int(np.isfinite(F).sum())
    ax.set_title(f"white: out of reach or within the singularity margin; {n} reachable grid points; "
                 f"median {np.nanmedian(F):.4g} Hz", fontsize=8)
    ax.legend(loc="upper right", fontsize=7.5)
    S.suptitle(fig, title or S.thesis_title(
        f"Natural frequency $f_{mode + 1}$ over the workspace, tool mass {m:g} kg", figure))
    return fig


def fig_frequency_map(modal_grid_artifact, out, mode: int = 0, *, figure: str | None = None,
                      title: str | None = None) -> Path:
    """Filled contour map of f_{mode+1} [Hz] over the reachable workspace [m] from a ``modal
    --grid`` artefact, colourbar in Hz, base joints and the case's Adept cycle marked, equal
    aspect (thesis figures 2.10, 2.11, 2.12 for mode = 0, 1, 2)."""
    return save(_draw_frequency_map(modal_grid_artifact, mode, figure=figure, title=title), out)


fig_frequency_map.draw = _draw_frequency_map  # type: ignore[attr-defined]


@S.styled
def _draw_payload(modal_grid_artifacts, labels=None, *, mode: int = 0, figure: str | None = "2.13",
                    title: str | None = None) -> Figure:
    arts = load_all(modal_grid_artifacts, "modal")
    arts = sorted(arts, key=lambda a: float(a.summary.get("payload", 0.0))) if labels is None else arts
    masses = [float(a.summary.get("payload", 0.0)) for a in arts]
    names = list(labels) if labels is not None else [f"$m_{{tool}}$ = {m:g} kg" for m in masses]
    n = len(arts)
    fig = Figure(figsize=(max(9.0, 3.1 * n), 5.8), layout="constrained")
    gs = fig.add_gridspec(2, n, height_ratios=[1.0, 1.0])
    all_f = []
    for i, (a, name) in enumerate(zip(arts, names)):
        ax = fig.add_subplot(gs[0, i])
        draw_map(fig, ax, a, mode, colorbar="horizontal", legend=False, cb_label=f"$f_{mode + 1}$ [Hz]",
                  n_lines=4)
        ax.set_title(f"({'abcdefgh'[i % 8]}) {name}")
        F = a["grid/frequencies"][..., mode]
        all_f.append(F[np.isfinite(F)])
    axh = fig.add_subplot(gs[1, :])
    lo = min(float(v.min()) for v in all_f)
    hi = max(float(v.max()) for v in all_f)
    bins = np.geomspace(lo * 0.95, hi * 1.05, 90)
    for i, (v, name) in enumerate(zip(all_f, names)):
        med = float(np.median(v))
        axh.hist(v, bins=bins, weights=np.full(v.size, 100.0 / v.size), histtype="stepfilled", alpha=0.35,
                 color=f"C{i}", ec=f"C{i}", lw=1.2, label=f"{name}: median {med:.3g} Hz")
        axh.axvline(med, color=f"C{i}", ls="--", lw=1.0)
    axh.set_xscale("log")
    from matplotlib.ticker import FixedLocator, NullFormatter, ScalarFormatter

    ticks = [t for t in (10, 15, 20, 30, 40, 50, 70, 100, 130, 150, 200, 300) if lo * 0.9 <= t <= hi * 1.1]
    axh.xaxis.set_major_locator(FixedLocator(ticks))
    axh.xaxis.set_major_formatter(ScalarFormatter())
    axh.xaxis.set_minor_formatter(NullFormatter())
    axh.set_xlabel(f"first natural frequency $f_{mode + 1}$ [Hz] (log scale)")
    axh.set_ylabel("share of reachable grid points per bin [%]")
    axh.set_title(f"({'abcdefgh'[n % 8]}) distribution of $f_{mode + 1}$ over the workspace (dashed: median)")
    # the map symbols go into the histogram's legend (proxy artists), not over a small map
    axh.plot([], [], ls="none", marker="^", ms=7, mfc="white", mec="k", mew=1.2, label="maps: base joints")
    axh.plot([], [], color="crimson", lw=1.2, label="maps: Adept cycle of the case")
    axh.legend(loc="upper right")
    S.suptitle(fig, title or S.thesis_title(f"Effect of the tool mass on $f_{mode + 1}$ over the workspace "
                                   "(maps: own colour scale each; white: out of reach)", figure))
    return fig


@public(_draw_payload, 1)
def fig_payload(modal_grid_artifacts, out, labels=None, *, mode: int = 0, figure: str | None = "2.13",
                  title: str | None = None) -> Path:
    """Effect of the tool mass on f1 (thesis figure 2.13) from ``modal --grid`` artefacts made
    with ``--payload`` 0, 1, 10, 100 kg: one f1 map per mass (each with its own colour
    scale, so the shape of the field stays readable) above the distribution of f1 over the
    reachable grid points (log frequency axis; the thesis's "major frequencies" 130, 100, 40,
    15 Hz read as the modes of these histograms)."""


# ----------------------------------------------------------------------------- chapter 4: along the cycle
def _along_figure(cases: Sequence[dict]) -> str | None:
    ms = {round(float(c.get("payload", 0.0)), 6) for c in cases}
    if ms == {0.1}:
        return "4.2"
    if ms == {6.0}:
        return "4.9"
    return None


@S.styled
def _draw_frequencies_along(modal_along_artifacts, labels=None, *, figure: str | None = None,
                            title: str | None = None) -> Figure:
    arts = load_all(modal_along_artifacts, "modal")
    for a in arts:
        if "along/frequencies" not in a.datasets:
            raise ValueError(f"{a.path}: not an along-the-cycle modal artefact (run `adeptsim modal CASE --along`)")
    cases = [S.case_of(a) for a in arts]
    groups = S.varying(cases)
    names = labels_for(arts, labels, default=("blend",))
    figure = _along_figure(cases) if figure is None else figure
    nk = arts[0]["along/frequencies"].shape[1]
    fig = Figure(figsize=(8.0, 2.35 * nk + 0.9), layout="constrained")
    axs = np.atleast_1d(fig.subplots(nk, 1, sharex=True))
    blends = len({c["path"]["blend"]["type"] for c in cases}) > 1
    for i, (a, c, name) in enumerate(zip(arts, cases, names)):
        st = S.style_for(cases, i, list(groups) + (["blend"] if blends else []))
        st.setdefault("linestyle", S.BLEND_LINESTYLES.get(c["path"]["blend"]["type"], "-"))
        t, F = a["along/t"], a["along/frequencies"]
        for k in range(nk):
            fk = F[:, k]
            mean, half = float(np.mean(fk)), 0.5 * float(np.max(fk) - np.min(fk))
            axs[k].plot(t, fk, label=f"{name}: {mean:.4g} ± {half:.2g} Hz", **st)
    for k in range(nk):
        axs[k].set_ylabel(f"$f_{k + 1}$ [Hz]")
        axs[k].legend(loc="best", fontsize=7.5, title="mean ± half range", title_fontsize=7.5)
    axs[-1].set_xlabel("time t [s]")
    axs[-1].set_xlim(float(min(a["along/t"][0] for a in arts)), float(max(a["along/t"][-1] for a in arts)))
    c0 = cases[0]
    sub = [f"payload {float(c0.get('payload', 0.0)):g} kg"] if "payload" not in groups else []
    if "law" not in groups:
        sub.append(S.law_label(c0))
    if "cycle_time" not in groups:
        sub.append(f"$t_f$ = {float(c0['profile']['cycle_time']):g} s")
    axs[0].set_title(", ".join(sub))
    S.suptitle(fig, title or S.thesis_title("First natural frequencies along the Adept cycle", figure))
    return fig


@public(_draw_frequencies_along, 2)
def fig_frequencies_along(modal_along_artifacts, labels, out, *, figure: str | None = None,
                          title: str | None = None) -> Path:
    """f1, f2, f3 [Hz] against time [s] along the cycle from ``modal --along`` artefacts, one
    stacked panel per frequency, line style per blend as in the thesis (- Lamé, -- clothoid,
    ... polar); legends give mean +- half range (thesis figures 4.2, 100 g, and 4.9, 6 kg,
    chosen from the payload).  ``labels=None`` builds them from the cases."""
