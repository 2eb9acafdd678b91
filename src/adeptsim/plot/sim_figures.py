"""Chapter 4 figures (simulation sets 1-4) drawn from ``simulate`` artefacts.

Same conventions as :mod:`adeptsim.plot.figures`: each ``fig_sim_*(sim_artifacts, out, ...)``
writes a PNG (``DPI`` dots per inch) and returns its path, ``fig_sim_*.draw(sim_artifacts,
...)`` returns the :class:`~matplotlib.figure.Figure`; artefacts may be
:class:`~adeptsim.artifacts.Artifact` objects or paths to ``simulate.h5`` files, and every
label comes from the artefacts' resolved cases (``case_yaml``).

The thesis superposes the 12 runs of a set (3 paths x 4 motion laws) in every figure:
colour = motion law (:data:`adeptsim.plot._labels.LAW_COLOURS`), line style = path
(- Lamé, -- clothoid, : polar, as in the captions of figures 4.4-4.17; the extended blends of
set 4 get dash-dot variants).  The legend is split accordingly (proxy artists, one column per
key) and sits below the panels, so that no legend covers a curve.  Lines are thin; the desired
motion, where drawn, is a wide grey line under the coloured actual motion.

:data:`SIM_FIGURES` maps the thesis figure ids ``fig_4_3`` ... ``fig_4_18`` to these functions
with the presets of each figure; :data:`SIM_FIGURE_INPUTS` says which runs each one expects.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from . import _labels as L
from .figures import DPI, _cycle_polyline, _load_all, _public, _styled, _suptitle, _title, _with

__all__ = [
    "DPI",
    "SIM_FIGURES",
    "SIM_FIGURE_INPUTS",
    "fig_sim_task_space",
    "fig_sim_position",
    "fig_sim_torques",
    "fig_sim_elastic",
    "fig_sim_spectra",
    "fig_sim_error_norms",
    "fig_sim_blends_compare",
]

LW = 0.8  # line width of the superposed runs
_DESIRED = {"color": "0.55", "lw": 2.6, "alpha": 0.45, "solid_capstyle": "butt", "zorder": 1}
_TF_LINE = {"color": "k", "ls": (0, (5, 2)), "lw": 0.9, "zorder": 4}
_HOLD_SPAN = {"color": "0.5", "alpha": 0.08, "lw": 0, "zorder": 0}
_SETTLE_SPAN = {"color": "tab:purple", "alpha": 0.13, "lw": 0, "zorder": 0}
#: Line styles of the extended blends of set 4 (the d = e blends keep L.BLEND_LINESTYLES).
_EXT_LINESTYLES = {"lame": "-.", "clothoid": (0, (7, 1.5, 1, 1.5, 1, 1.5)), "polar": (0, (1, 3)),
                   "sharp": (0, (3, 3))}
_BLEND_ORDER = ("lame", "clothoid", "polar", "sharp")
#: Elastic coordinates: (block name, link, columns of sim/q_e) for 3 modes per link.
_BLOCKS = {"bending": (("q_{e11}", "left proximal link", 0), ("q_{e21}", "right proximal link", 6)),
           "axial": (("q_{e12}", "left distal link", 3), ("q_{e22}", "right distal link", 9))}
_KIND_TEXT = {"bending": "bending of the proximal links", "axial": "tension-compression of the distal links"}


# ----------------------------------------------------------------------------- plumbing
def _cases(arts) -> list[dict]:
    return [L.case_of(a) for a in arts]


def _path_key(case: dict) -> tuple:
    b = case.get("path", {}).get("blend", {})
    return (b.get("type", "?"), round(float(b.get("d", 0.0)), 9), round(float(b.get("e", 0.0)), 9))


def _law_key(case: dict) -> tuple:
    return (case.get("profile", {}).get("law"), L.accel_fraction(case))


def _payload(case: dict) -> float:
    return float(case.get("payload", 0.0))


def _cycle_time(case: dict) -> float:
    return float(case["profile"]["cycle_time"])


def _extended(case: dict) -> bool:
    b = case["path"]["blend"]
    return b.get("type") != "sharp" and abs(float(b["d"]) - float(b["e"])) > 1e-12


def _paths(cases: Sequence[dict]) -> dict[tuple, dict]:
    """Path key -> {"ls", "label", "order"} for the paths among ``cases`` (thesis line styles)."""
    keys = sorted({_path_key(c) for c in cases},
                  key=lambda k: (_BLEND_ORDER.index(k[0]) if k[0] in _BLEND_ORDER else 9, k[0], k[2] - k[1], k[2]))
    first = {c_key: next(c for c in cases if _path_key(c) == c_key) for c_key in keys}
    out: dict[tuple, dict] = {}
    for n, k in enumerate(keys):
        same = [kk for kk in keys if kk[0] == k[0]]
        c = first[k]
        base = same.index(k) == 0
        ls = L.BLEND_LINESTYLES.get(k[0], "-") if base else _EXT_LINESTYLES.get(k[0], (0, (2, 2)))
        label = L.blend_label(c) if len(same) > 1 or len(keys) > 3 else L.blend_name(c)
        out[k] = {"ls": ls, "label": label, "order": n}
    return out


def _laws(cases: Sequence[dict]) -> dict[tuple, dict]:
    """Law key -> {"color", "label"} for the laws among ``cases`` (one colour per law)."""
    order = list(L.LAW_COLOURS)
    keys = sorted({_law_key(c) for c in cases},
                  key=lambda k: (order.index(k) if k in order else 9, str(k)))
    out = {}
    for i, k in enumerate(keys):
        c = next(c for c in cases if _law_key(c) == k)
        out[k] = {"color": L.law_colour(c, i), "label": L.law_label(c)}
    return out


def _style(case: dict, paths: dict, laws: dict, **kw) -> dict:
    st = {"color": laws[_law_key(case)]["color"], "linestyle": paths[_path_key(case)]["ls"], "lw": LW}
    st.update(kw)
    return st


def _sorted(arts, cases):
    """Draw order: laws, then paths (so that each law's runs sit together in z)."""
    paths, laws = _paths(cases), _laws(cases)
    lk = list(laws)
    idx = sorted(range(len(arts)), key=lambda i: (lk.index(_law_key(cases[i])), paths[_path_key(cases[i])]["order"]))
    return [arts[i] for i in idx], [cases[i] for i in idx]


def _runs(sim_artifacts):
    """The ``simulate`` artefacts in draw order with their cases and path / law keys."""
    arts = _load_all(sim_artifacts, "simulate")
    arts, cases = _sorted(arts, _cases(arts))
    return arts, cases, _paths(cases), _laws(cases)


def _invisible() -> Line2D:
    return Line2D([], [], color="none", lw=0)


def _legend_below(fig: Figure, columns: Sequence[tuple[str, Sequence[tuple[Any, str]]]], fontsize: float = 7.5):
    """One figure legend below the panels, one column per key: ``columns`` are (header,
    [(proxy artist, label), ...]); headers are set in bold."""
    columns = [(h, list(e)) for h, e in columns if e]
    rows = max(len(e) for _, e in columns) + 1
    handles, labels, heads = [], [], set()
    for head, entries in columns:
        handles.append(_invisible())
        labels.append(head)
        heads.add(len(labels) - 1)
        for h, lab in entries:
            handles.append(h)
            labels.append(lab)
        for _ in range(rows - 1 - len(entries)):
            handles.append(_invisible())
            labels.append("")
    leg = fig.legend(handles, labels, loc="outside lower center", ncol=len(columns), fontsize=fontsize,
                     handlelength=3.2, columnspacing=1.6, frameon=True)
    for i, txt in enumerate(leg.get_texts()):
        if i in heads:
            txt.set_fontweight("bold")
    return leg


def _key_columns(cases: Sequence[dict], extras: Sequence[tuple[Any, str]] = (), *, colour_by_path: bool = False):
    paths, laws = _paths(cases), _laws(cases)
    cols = []
    if colour_by_path:
        cols.append(("path", [(Line2D([], [], color=f"C{p['order'] % 10}", ls=p["ls"], lw=1.4), p["label"])
                              for p in paths.values()]))
    else:
        if len(laws) > 1 or len(paths) == 1:
            cols.append(("motion law (colour)", [(Line2D([], [], color=v["color"], lw=1.8), v["label"])
                                                 for v in laws.values()]))
        if len(paths) > 1 or len(laws) == 1:
            cols.append(("path (line style)", [(Line2D([], [], color="k", ls=v["ls"], lw=1.1), v["label"])
                                               for v in paths.values()]))
    if extras:
        cols.append(("marks", list(extras)))
    return cols


def _set_of(cases: Sequence[dict]) -> int | None:
    """Simulation set of the thesis (1-4) these cases belong to, from payload and t_f."""
    ms = {round(_payload(c), 6) for c in cases}
    tfs = {round(_cycle_time(c), 6) for c in cases}
    if ms == {0.1} and tfs == {0.3}:
        return 1
    if ms == {6.0} and tfs == {0.43}:
        return 4 if any(_extended(c) for c in cases) else 2
    if ms == {6.0} and tfs == {0.215}:
        return 3
    return None


def _auto_figure(cases, table: dict[int, str]) -> str | None:
    return table.get(_set_of(cases))


def _conditions(cases: Sequence[dict]) -> str:
    ms = sorted({_payload(c) for c in cases})
    tfs = sorted({_cycle_time(c) for c in cases})
    m = ", ".join(f"{x * 1e3:g} g" if x < 1 else f"{x:g} kg" for x in ms)
    t = ", ".join(f"{x:g}" for x in tfs)
    n = len(cases)
    return f"payload {m}, $t_f$ = {t} s ({n} run{'s' if n != 1 else ''})"


def _tf(a) -> float:
    return float(a.attrs["cycle_time_s"])


def _jump_times(a) -> np.ndarray:
    """Times of the jumps of the desired acceleration (repeated time nodes), t_f excluded."""
    t = a["sim/t"]
    j = t[1:][np.diff(t) == 0.0]
    return j[np.abs(j - _tf(a)) > 1e-12]


def _mark_tf(ax, arts, label: bool = False) -> None:
    tmax = max(float(a["sim/t"][-1]) for a in arts)
    for k, tf in enumerate(sorted({round(_tf(a), 12) for a in arts})):
        ax.axvline(tf, **_TF_LINE)
        if k == 0:
            ax.axvspan(tf, tmax, **_HOLD_SPAN)
            ax.annotate("$t_f$", (tf, 1.0), xycoords=("data", "axes fraction"), xytext=(3, -3),
                        textcoords="offset points", ha="left", va="top", fontsize=8)


def _tf_extras() -> list[tuple[Any, str]]:
    return [(Line2D([], [], **{k: v for k, v in _TF_LINE.items() if k != "zorder"}), "$t_f$ (end of the motion)"),
            (Patch(color="0.5", alpha=0.2, lw=0), "hold at the place point")]


def _desired_extra() -> tuple[Any, str]:
    return (Line2D([], [], **{k: v for k, v in _DESIRED.items() if k not in ("zorder", "solid_capstyle")}),
            "desired (grey, wide)")


def _mark_jumps(ax, arts, cases, laws) -> bool:
    """▼ at the top of ``ax`` at the acceleration jumps of each law (one mark per law and time)."""
    seen: set = set()
    any_mark = False
    for a, c in zip(arts, cases):
        col = laws[_law_key(c)]["color"]
        for tj in _jump_times(a):
            key = (col, round(float(tj), 9))
            if key in seen:
                continue
            seen.add(key)
            ax.plot([tj], [1.0], transform=ax.get_xaxis_transform(), ls="none", marker="v", ms=5, mfc=col,
                    mec="k", mew=0.4, clip_on=False, zorder=6)
            any_mark = True
    return any_mark


def _jump_extra() -> tuple[Any, str]:
    return (Line2D([], [], ls="none", marker="v", ms=5, mfc="0.6", mec="k", mew=0.4),
            "jump of the desired acceleration (law colour)")


def _xlim_t(ax, arts) -> None:
    ax.set_xlim(float(min(a["sim/t"][0] for a in arts)), float(max(a["sim/t"][-1] for a in arts)))


def _unit(max_m: float) -> tuple[float, str]:
    """Scale and unit for a length: µm below 2 mm, else mm."""
    return (1e6, "µm") if max_m < 2e-3 else (1e3, "mm")


def _log_floor(ax, values: Sequence[np.ndarray], decades: float = 4.0) -> None:
    top = max(float(np.max(v)) for v in values if v.size)
    ax.set_ylim(top * 10.0 ** (-decades), top * 2.5)


def _subtitle(cases) -> str:
    return _conditions(cases)


# ----------------------------------------------------------------------------- task space (4.3, 4.10, 4.17)
_TASK_FIG = {1: "4.3", 2: "4.10", 3: "4.17"}


@_styled
def _draw_task_space(sim_artifacts, *, figure: str | None = None, title: str | None = None) -> Figure:
    arts, cases, paths, laws = _runs(sim_artifacts)
    figure = _auto_figure(cases, _TASK_FIG) if figure is None else figure
    fig = Figure(figsize=(9.0, 7.6), layout="constrained")
    ax_v, ax_a = fig.subplots(2, 1, sharex=True)
    for a in arts:
        t = a["sim/t"]
        ax_v.plot(t, np.linalg.norm(a["sim/V_desired"], axis=1), **_DESIRED)
        ax_a.plot(t, np.linalg.norm(a["sim/A_desired"], axis=1), **_DESIRED)
    amax = []
    for a, c in zip(arts, cases):
        st = _style(c, paths, laws, zorder=3)
        t = a["sim/t"]
        ax_v.plot(t, np.linalg.norm(a["sim/V_actual"], axis=1), **st)
        acc = np.linalg.norm(a["sim/A_actual"], axis=1)
        ax_a.plot(t, acc, **st)
        amax.append(float(acc.max()))
    for ax in (ax_v, ax_a):
        _mark_tf(ax, arts)
    ax_v.set_ylabel("speed ‖Ẋ‖ [m/s]")
    ax_a.set_ylabel("acceleration ‖Ẍ‖ [m/s²]")
    ax_a.set_xlabel("time t [s]")
    ax_v.set_ylim(bottom=0.0)
    ax_a.set_ylim(0.0, 1.05 * max(amax))
    _xlim_t(ax_a, arts)
    ax_v.set_title("(a) end-effector speed: actual (elastic model, coloured) and desired (grey)")
    ax_a.set_title(f"(b) acceleration norm: actual and desired; peaks of the actual motion "
                   f"{min(amax):.4g}–{max(amax):.4g} m/s²")
    _legend_below(fig, _key_columns(cases, [_desired_extra(), *_tf_extras()]))
    _suptitle(fig, title or _title(f"Task-space speed and acceleration with elastic deformation, {_subtitle(cases)}",
                                   figure))
    return fig


@_public(_draw_task_space, 1)
def fig_sim_task_space(sim_artifacts, out, *, figure: str | None = None, title: str | None = None) -> Path:
    """Speed ‖Ẋ‖ [m/s] and acceleration norm ‖Ẍ‖ [m/s²] against time [s] of the actual (elastic)
    end-effector motion, over the desired motion in grey, with t_f and the hold window
    marked (thesis figures 4.3 set 1, 4.10 set 2, 4.17 set 3; chosen from payload and t_f)."""


# ----------------------------------------------------------------------------- position (4.16)
_POSITION_FIG = {3: "4.16"}


@_styled
def _draw_position(sim_artifacts, *, window: float | None = None, figure: str | None = None,
                   title: str | None = None) -> Figure:
    arts, cases, paths, laws = _runs(sim_artifacts)
    figure = _auto_figure(cases, _POSITION_FIG) if figure is None else figure
    fig = Figure(figsize=(10.0, 7.4), layout="constrained")
    gs = fig.add_gridspec(2, 2, width_ratios=[1.0, 1.5])
    ax_p = fig.add_subplot(gs[:, 0])
    ax_x = fig.add_subplot(gs[0, 1])
    ax_y = fig.add_subplot(gs[1, 1], sharex=ax_x)
    emax = max(float(np.max(np.abs(a["sim/position_error"]))) for a in arts)
    s, unit = _unit(emax)
    lift = max(float(c["path"]["lift"]) for c in cases)
    win = float(window) if window is not None else 1.2 * lift
    for a in arts:  # desired path near the place point [mm]
        i_f = int(a.attrs["i_f"])
        Xp = a["sim/X_desired"][i_f]
        Xd = a["sim/X_desired"] - Xp
        near = np.linalg.norm(Xd, axis=1) <= win
        ax_p.plot(Xd[near, 0] * 1e3, Xd[near, 1] * 1e3, **_DESIRED)
    xs = []
    for a, c in zip(arts, cases):
        st = _style(c, paths, laws, zorder=3)
        i_f = int(a.attrs["i_f"])
        Xp = a["sim/X_desired"][i_f]
        Xa = a["sim/X_actual"] - Xp
        near = np.linalg.norm(a["sim/X_desired"] - Xp, axis=1) <= win
        ax_p.plot(Xa[near, 0] * 1e3, Xa[near, 1] * 1e3, **st)
        xs.append(Xa[near, 0] * 1e3)
        t, e = a["sim/t"], a["sim/position_error"]
        ax_x.plot(t, e[:, 0] * s, **st)
        ax_y.plot(t, e[:, 1] * s, **st)
    ax_p.plot([0.0], [0.0], ls="none", marker="+", ms=12, mew=1.4, color="k", zorder=6)
    ax_p.annotate("place point", (0.0, 0.0), xytext=(12, -14), textcoords="offset points", fontsize=8, zorder=7,
                  bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "0.6", "alpha": 0.9},
                  arrowprops={"arrowstyle": "-", "color": "0.3", "lw": 0.6})
    lo, hi = np.percentile(np.concatenate(xs), [0.0, 100.0])
    pad = 0.08 * max(hi - lo, 1e-3)
    ax_p.set_xlim(lo - pad, hi + pad)
    ax_p.set_aspect("equal", adjustable="datalim")  # to scale: deflections against the path's geometry
    ax_p.invert_yaxis()  # the lift goes towards the base (−y): draw the descent downwards
    ax_p.set_xlabel("x − x$_{place}$ [mm]")
    ax_p.set_ylabel("y − y$_{place}$ [mm] (axis inverted: descent drawn downwards)")
    ax_p.set_title(f"(a) end-effector path within {win * 1e3:g} mm of the place point\n(to scale; desired in grey)")
    for ax in (ax_x, ax_y):
        _mark_tf(ax, arts)
        ax.axhline(0.0, color="0.4", lw=0.6)
    ax_x.set_ylabel(f"e$_x$ = x$_{{actual}}$ − x$_{{desired}}$ [{unit}]")
    ax_y.set_ylabel(f"e$_y$ = y$_{{actual}}$ − y$_{{desired}}$ [{unit}]")
    ax_y.set_xlabel("time t [s]")
    ax_x.tick_params(labelbottom=False)
    _xlim_t(ax_y, arts)
    ax_x.set_title("(b) position error along x (includes the static sag under gravity and payload)")
    ax_y.set_title("(c) position error along y")
    _legend_below(fig, _key_columns(cases, [_desired_extra(), *_tf_extras()]))
    _suptitle(fig, title or _title(f"Task-space position near the place point, {_subtitle(cases)}", figure))
    return fig


@_public(_draw_position, 1)
def fig_sim_position(sim_artifacts, out, *, window: float | None = None, figure: str | None = None,
                     title: str | None = None) -> Path:
    """(a) End-effector path, actual over desired (grey), within ``window`` [m] (default 1.2 x
    the lift) of the place point [mm]; (b, c) position error components x, y against time
    [µm, or mm when they exceed 2 mm] (thesis figure 4.16, set 3)."""


# ----------------------------------------------------------------------------- torques (4.4, 4.11)
_TORQUE_FIG = {1: "4.4", 2: "4.11"}
_SIDE = ("left", "right")
_ACT = ("11", "21")


@_styled
def _draw_torques(sim_artifacts, *, figure: str | None = None, title: str | None = None) -> Figure:
    arts, cases, paths, laws = _runs(sim_artifacts)
    figure = _auto_figure(cases, _TORQUE_FIG) if figure is None else figure
    fig = Figure(figsize=(9.0, 7.6), layout="constrained")
    axs = fig.subplots(2, 1, sharex=True, sharey=True)
    peaks = np.array([np.max(np.abs(a["sim/tau"]), axis=0) for a in arts])
    for a, c in zip(arts, cases):
        st = _style(c, paths, laws, zorder=3)
        for j, ax in enumerate(axs):
            ax.plot(a["sim/t"], a["sim/tau"][:, j], **st)
    jumps = False
    for j, ax in enumerate(axs):
        _mark_tf(ax, arts)
        jumps = _mark_jumps(ax, arts, cases, laws) or jumps
        ax.axhline(0.0, color="0.4", lw=0.6)
        ax.set_ylabel(rf"$\tau_{{{_ACT[j]}}}$ [N m]")
        ax.set_title(f"({'ab'[j]}) {_SIDE[j]} actuator q{_ACT[j]}: peak |τ| {peaks[:, j].min():.4g}–"
                     f"{peaks[:, j].max():.4g} N m over the runs", loc="left")
    axs[-1].set_xlabel("time t [s]")
    _xlim_t(axs[-1], arts)
    extras = [*_tf_extras()] + ([_jump_extra()] if jumps else [])
    _legend_below(fig, _key_columns(cases, extras))
    _suptitle(fig, title or _title(f"Actuator torques (inverse dynamic model, eq. 2.50), {_subtitle(cases)}", figure))
    return fig


@_public(_draw_torques, 1)
def fig_sim_torques(sim_artifacts, out, *, figure: str | None = None, title: str | None = None) -> Path:
    """Torques τ11, τ21 [N m] of the left and right actuators against time [s], with t_f, the
    hold window and the jumps of the desired acceleration (▼, law colour) marked (thesis
    figures 4.4 set 1, 4.11 set 2)."""


# ----------------------------------------------------------------------------- elastic coordinates (4.5, 4.6, 4.12, 4.13)
_ELASTIC_FIG = {("bending", 1): "4.5", ("axial", 1): "4.6", ("bending", 2): "4.12", ("axial", 2): "4.13"}


@_styled
def _draw_elastic(sim_artifacts, *, kind: str = "both", modes: Sequence[int] = (0,), figure: str | None = None,
                  title: str | None = None) -> Figure:
    if kind not in ("bending", "axial", "both"):
        raise ValueError(f"kind = {kind!r}; expected 'bending', 'axial' or 'both'")
    arts, cases, paths, laws = _runs(sim_artifacts)
    kinds = ["bending", "axial"] if kind == "both" else [kind]
    if figure is None and kind != "both":
        figure = _ELASTIC_FIG.get((kind, _set_of(cases)))
    ne = arts[0]["sim/q_e"].shape[1]
    if ne != 12:
        raise ValueError(f"{arts[0].path}: {ne} elastic coordinates; these panels need 3 modes per link (12)")
    modes = [int(m) for m in modes]
    if not modes or any(not 0 <= m < 3 for m in modes):
        raise ValueError(f"modes = {modes!r}; expected mode indices in 0..2")
    # several modes share the path style; the higher ones are drawn fainter
    alphas = {m: (1.0 if k == 0 else 0.55) for k, m in enumerate(modes)}
    nrow, ncol = 2, len(kinds)
    fig = Figure(figsize=(9.0 if ncol == 1 else 12.0, 7.4), layout="constrained")
    axs = np.atleast_2d(fig.subplots(nrow, ncol, sharex=True, squeeze=False))
    n_panel = 0
    for col, kd in enumerate(kinds):
        for row, (sym, link, c0) in enumerate(_BLOCKS[kd]):
            ax = axs[row, col] if ncol == 2 else axs[row, 0]
            qb = [a["sim/q_e"][:, c0:c0 + 3] for a in arts]
            top = max(float(np.max(np.abs(q[:, modes]))) for q in qb)
            s, unit = _unit(top)
            for a, c, q in zip(arts, cases, qb):
                for m in modes:
                    ax.plot(a["sim/t"], q[:, m] * s, **_style(c, paths, laws, alpha=alphas[m], zorder=3))
            _mark_tf(ax, arts)
            ax.axhline(0.0, color="0.4", lw=0.6)
            ratio = []
            for m in range(3):
                if m not in modes:
                    ratio.append(max(float(np.max(np.abs(q[:, m]))) for q in qb) / max(top, 1e-300))
            mode_txt = ", ".join(str(m + 1) for m in modes)
            sub = f"$\\mathbf{{{sym}}}$, {link}: mode{'s' if len(modes) > 1 else ''} {mode_txt}"
            if ratio:
                sub += f" (the other modes peak at ≤ {100 * max(ratio):.2g} % of this)"
            ax.set_title(f"({'abcd'[n_panel]}) {sub}", loc="left", fontsize=8.5)
            ax.set_ylabel(f"modal amplitude [{unit}]")
            n_panel += 1
    for ax in axs[-1]:
        ax.set_xlabel("time t [s]")
        _xlim_t(ax, arts)
    what = " and ".join(_KIND_TEXT[k] for k in kinds)
    _legend_below(fig, _key_columns(cases, _tf_extras()))
    _suptitle(fig, title or _title(f"Elastic coordinates: {what}, {_subtitle(cases)}", figure))
    return fig


@_public(_draw_elastic, 1)
def fig_sim_elastic(sim_artifacts, out, *, kind: str = "both", modes: Sequence[int] = (0,),
                    figure: str | None = None, title: str | None = None) -> Path:
    """Elastic coordinates [µm] against time [s]: ``kind='bending'`` q_e11, q_e21 (proximal
    links, thesis figures 4.5 set 1 and 4.12 set 2), ``'axial'`` q_e12, q_e22 (distal links,
    4.6 and 4.13) or ``'both'`` (2 x 2 panels).  ``modes``: which of the 3 modes per link
    (default the first, which carries > 95 % of the amplitude; the panel titles give the
    peak of the others relative to it)."""


# ----------------------------------------------------------------------------- spectra (4.7, 4.14)
_SPECTRA_FIG = {1: "4.7", 2: "4.14"}


def _modal_bands(modal_artifacts, fmax: float) -> list[tuple[int, float, float]]:
    """(mode, min, max) [Hz] of the natural frequencies along the cycle from ``modal --along``
    artefacts (JSON ``along_band_hz``, or the ``along/frequencies`` dataset), below ``fmax``."""
    if modal_artifacts is None:
        return []
    arts = _load_all(modal_artifacts, "modal")
    lo: dict[int, float] = {}
    hi: dict[int, float] = {}
    for a in arts:
        if "along/frequencies" in a.datasets:
            F = np.asarray(a["along/frequencies"], dtype=float)
            rows = [(float(np.min(F[:, k])), float(np.max(F[:, k]))) for k in range(F.shape[1])]
        elif "along_band_hz" in a.json:
            rows = [(float(r[0]), float(r[1])) for r in a.json["along_band_hz"]]
        else:
            raise ValueError(f"{a.path}: not an along-the-cycle modal artefact (run `adeptsim modal CASE --along`)")
        for k, (x0, x1) in enumerate(rows):
            lo[k] = min(lo.get(k, np.inf), x0)
            hi[k] = max(hi.get(k, -np.inf), x1)
    return [(k, lo[k], hi[k]) for k in sorted(lo) if lo[k] <= fmax]


_BAND_COLOURS = ("tab:olive", "tab:cyan", "tab:pink")


def _spectrum(ax, arts, cases, paths, laws, fmax, *, peaks: int, colour_by_path: bool = False) -> list[np.ndarray]:
    vals = []
    for a, c in zip(arts, cases):
        st = _style(c, paths, laws, zorder=3)
        if colour_by_path:
            st["color"] = f"C{paths[_path_key(c)]['order'] % 10}"
        f, P = a["spectrum/f"], a["spectrum/psd_q_e"] * 1e12  # m²/Hz -> µm²/Hz
        m = (f <= fmax) & (P > 0)
        ax.semilogy(f[m], P[m], **st)
        vals.append(P[m])
        for fp in list(a.json.get("psd_peaks_hz", []) or [])[:peaks]:
            if float(fp) <= fmax:
                k = int(np.argmin(np.abs(f - float(fp))))
                ax.plot([f[k]], [P[k]], ls="none", marker="o", ms=3.2, mfc="none", mec=st["color"], mew=0.8,
                        zorder=5)
    return vals


@_styled
def _draw_spectra(sim_artifacts, *, modal=None, mark_hz: Sequence[float] | None = None, fmax: float = 700.0,
                  peaks: int = 2, figure: str | None = None, title: str | None = None) -> Figure:
    arts, cases, paths, laws = _runs(sim_artifacts)
    figure = _auto_figure(cases, _SPECTRA_FIG) if figure is None else figure
    fig = Figure(figsize=(9.0, 6.4), layout="constrained")
    ax = fig.add_subplot()
    vals = _spectrum(ax, arts, cases, paths, laws, fmax, peaks=peaks)
    extras: list[tuple[Any, str]] = []
    for k, x0, x1 in _modal_bands(modal, fmax):
        colr = _BAND_COLOURS[k % len(_BAND_COLOURS)]
        ax.axvspan(x0, x1, color=colr, alpha=0.25, lw=0, zorder=0)
        extras.append((Patch(color=colr, alpha=0.35, lw=0), f"$f_{k + 1}$ along the cycle: {x0:.4g}–{x1:.4g} Hz"))
    for n, fk in enumerate(mark_hz or ()):
        ax.axvline(float(fk), color="0.3", ls=(0, (1, 2)), lw=1.0, zorder=2)
        if n == 0:
            extras.append((Line2D([], [], color="0.3", ls=(0, (1, 2)), lw=1.0), "natural frequencies (given)"))
    if peaks > 0:
        extras.append((Line2D([], [], ls="none", marker="o", ms=3.5, mfc="none", mec="0.3", mew=0.8),
                       f"PSD peaks of each run (JSON psd_peaks_hz, highest {peaks})"))
    _log_floor(ax, vals, decades=7.0)
    ax.set_xlim(0.0, fmax)
    ax.set_xlabel("frequency f [Hz]")
    ax.set_ylabel("PSD of q$_e$, summed over the elastic coordinates [µm²/Hz]")
    df = float(np.median(np.diff(arts[0]["spectrum/f"])))
    ax.set_title(f"Welch PSD ({df:g} Hz resolution) over the cycle and the hold window; 0–{fmax:g} Hz")
    _legend_below(fig, _key_columns(cases, extras))
    _suptitle(fig, title or _title(f"Spectral content of the elastic coordinates, {_subtitle(cases)}", figure))
    return fig


@_public(_draw_spectra, 1)
def fig_sim_spectra(sim_artifacts, out, *, modal=None, mark_hz: Sequence[float] | None = None, fmax: float = 700.0,
                    peaks: int = 2, figure: str | None = None, title: str | None = None) -> Path:
    """PSD of q_e summed over the coordinates [µm²/Hz, log] from 0 to ``fmax`` [Hz] (thesis
    figures 4.7 set 1, 4.14 set 2).  ``modal``: ``modal --along`` artefacts whose f1, f2 bands
    along the cycle are shaded; ``mark_hz``: frequencies drawn as dotted lines; ``peaks``: how
    many of each run's ``psd_peaks_hz`` (JSON) to mark with ○."""


# ----------------------------------------------------------------------------- error norms (4.8, 4.15)
_ERROR_FIG = {1: "4.8", 2: "4.15"}


@_styled
def _draw_error_norms(sim_artifacts, *, figure: str | None = None, title: str | None = None) -> Figure:
    arts, cases, paths, laws = _runs(sim_artifacts)
    figure = _auto_figure(cases, _ERROR_FIG) if figure is None else figure
    fig = Figure(figsize=(11.0, 7.8), layout="constrained")
    axs = fig.subplots(2, 2)
    ax_p, ax_s, ax_v, ax_a = axs[0, 0], axs[0, 1], axs[1, 0], axs[1, 1]
    ax_v.sharex(ax_p)
    ax_a.sharex(ax_p)
    ep = [np.linalg.norm(a["sim/position_error"], axis=1) for a in arts]
    dev = [np.linalg.norm(a["sim/X_actual"] - a["sim/X_static"][None, :], axis=1) for a in arts]
    after = [a["sim/t"] > _tf(a) for a in arts]
    s, unit = _unit(max(max(float(e.max()) for e in ep), max(float(d[m].max()) for d, m in zip(dev, after))))
    vals = {"p": [], "s": [], "v": [], "a": []}
    for a, c, e, d, m in zip(arts, cases, ep, dev, after):
        st = _style(c, paths, laws, zorder=3)
        t = a["sim/t"]
        ax_p.semilogy(t, e * s, **st)
        ax_s.semilogy((t[m] - _tf(a)) * 1e3, d[m] * s, **st)
        ev = np.linalg.norm(a["sim/velocity_error"], axis=1) * 1e3
        ea = np.linalg.norm(a["sim/accel_error"], axis=1)
        ax_v.semilogy(t, ev, **st)
        ax_a.semilogy(t, ea, **st)
        vals["p"].append(e * s)
        vals["s"].append(d[m] * s)
        vals["v"].append(ev)
        vals["a"].append(ea)
    extras: list[tuple[Any, str]] = list(_tf_extras())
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
        ax_s.axhspan(b * s * 1e-9, b * s, **_SETTLE_SPAN)  # log axis: from far below the floor
        ax_s.axhline(b * s, color="indigo", lw=1.1, zorder=4)
        if k == 0:
            extras.append((Patch(facecolor=(0.58, 0.4, 0.74, 0.3), edgecolor="indigo", lw=1.1),
                           "settle band ‖X − X$_{static}$‖ ≤ "
                           f"{', '.join(f'{x * s:.3g}' for x in bands)} {unit}"))
    for ax in (ax_p, ax_v, ax_a):
        _mark_tf(ax, arts)
    _log_floor(ax_p, vals["p"], 3.5)
    _log_floor(ax_s, vals["s"] + [np.array([b * s for b in bands])], 3.0)
    _log_floor(ax_v, vals["v"], 4.0)
    _log_floor(ax_a, vals["a"], 4.0)
    ax_p.set_ylabel(f"‖X$_{{actual}}$ − X$_{{desired}}$‖ [{unit}]")
    ax_s.set_ylabel(f"‖X$_{{actual}}$ − X$_{{static}}$‖ [{unit}]")
    ax_v.set_ylabel("‖Ẋ$_{actual}$ − Ẋ$_{desired}$‖ [mm/s]")
    ax_a.set_ylabel("‖Ẍ$_{actual}$ − Ẍ$_{desired}$‖ [m/s²]")
    for ax in (ax_p, ax_v, ax_a):
        ax.set_xlabel("time t [s]")
    _xlim_t(ax_p, arts)
    ax_s.set_xlabel("time after $t_f$, t − $t_f$ [ms]")
    ax_s.set_xlim(0.0, max(float(a["sim/t"][-1]) - _tf(a) for a in arts) * 1e3)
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
    _legend_below(fig, _key_columns(cases, extras))
    _suptitle(fig, title or _title(f"Error norms in the task space, {_subtitle(cases)}", figure))
    return fig


@_public(_draw_error_norms, 1)
def fig_sim_error_norms(sim_artifacts, out, *, figure: str | None = None, title: str | None = None) -> Path:
    """Norms of the task-space errors against time, log scales: (a) position [µm] with the static
    sag at the place point, (b) the hold window's vibration about the static equilibrium
    ‖X − X_static‖ [µm] with ``simulation.settle_band`` (the settling-time criterion), (c)
    velocity [mm/s], (d) acceleration [m/s²] (thesis figures 4.8 set 1, 4.15 set 2)."""


# ----------------------------------------------------------------------------- set 4: blend lengths (4.18)
def _path_length(a) -> float:
    i_f = int(a.attrs["i_f"])
    X = a["sim/X_desired"][: i_f + 1]
    return float(np.sum(np.linalg.norm(np.diff(X, axis=0), axis=1)))


@_styled
def _draw_blends_compare(sim_artifacts, *, law: str | None = "poly7", modal=None, fmax: float = 700.0,
                         figure: str | None = "4.18", title: str | None = None) -> Figure:
    arts = _load_all(sim_artifacts, "simulate")
    cases = _cases(arts)
    if law is not None:
        keep = [i for i, c in enumerate(cases) if c["profile"]["law"] == law]
        if not keep:
            raise ValueError(f"no run with profile.law = {law!r} among the {len(arts)} artefacts")
        arts, cases = [arts[i] for i in keep], [cases[i] for i in keep]
    arts, cases = _sorted(arts, cases)
    paths, laws = _paths(cases), _laws(cases)
    by_path = len(laws) == 1
    fig = Figure(figsize=(11.0, 9.6), layout="constrained")
    gs = fig.add_gridspec(3, 2, height_ratios=[1.0, 1.05, 1.05])
    ax_g = fig.add_subplot(gs[0, :])
    ax_v = fig.add_subplot(gs[1, 0])
    ax_a = fig.add_subplot(gs[1, 1], sharex=ax_v)
    ax_f = fig.add_subplot(gs[2, :])

    def st_of(c, **kw):
        st = _style(c, paths, laws, **kw)
        if by_path:
            st["color"] = f"C{paths[_path_key(c)]['order'] % 10}"
            st["lw"] = 1.1
        return st

    sharp = _cycle_polyline(cases[0]) * 1e3
    ax_g.plot(sharp[:, 0], sharp[:, 1], color="0.6", ls=(0, (4, 3)), lw=1.0)
    for a in arts:
        t = a["sim/t"]
        ax_v.plot(t, np.linalg.norm(a["sim/V_desired"], axis=1), **_DESIRED)
        ax_a.plot(t, np.linalg.norm(a["sim/A_desired"], axis=1), **_DESIRED)
    amax = []
    path_entries = []
    seen = set()
    for a, c in zip(arts, cases):
        st = st_of(c, zorder=3)
        i_f = int(a.attrs["i_f"])
        X = a["sim/X_desired"][: i_f + 1] * 1e3
        if _path_key(c) not in seen:
            seen.add(_path_key(c))
            ax_g.plot(X[:, 0], X[:, 1], **st)
            tau = max(a.json["max_torque_nm"])
            path_entries.append((Line2D([], [], color=st["color"], ls=st["linestyle"], lw=1.4),
                                 f"{paths[_path_key(c)]['label']}: length {_path_length(a) * 1e3:.1f} mm"
                                 + (f", peak torque {tau:.3g} N m" if by_path else "")))
        t = a["sim/t"]
        ax_v.plot(t, np.linalg.norm(a["sim/V_actual"], axis=1), **st)
        acc = np.linalg.norm(a["sim/A_actual"], axis=1)
        ax_a.plot(t, acc, **st)
        amax.append(float(acc.max()))
    vals = _spectrum(ax_f, arts, cases, paths, laws, fmax, peaks=2, colour_by_path=by_path)
    extras: list[tuple[Any, str]] = [_desired_extra(), *_tf_extras()]
    for k, x0, x1 in _modal_bands(modal, fmax):
        colr = _BAND_COLOURS[k % len(_BAND_COLOURS)]
        ax_f.axvspan(x0, x1, color=colr, alpha=0.25, lw=0, zorder=0)
        extras.append((Patch(color=colr, alpha=0.35, lw=0), f"$f_{k + 1}$ along the cycle: {x0:.4g}–{x1:.4g} Hz"))
    extras.append((Line2D([], [], ls="none", marker="o", ms=3.5, mfc="none", mec="0.3", mew=0.8),
                   "PSD peaks of each run (JSON, highest 2)"))
    extras.append((Line2D([], [], color="0.6", ls=(0, (4, 3)), lw=1.0), "unblended cycle"))
    for ax in (ax_v, ax_a):
        _mark_tf(ax, arts)
    ax_g.invert_yaxis()
    ax_g.set_xlabel("x [mm]")
    ax_g.set_ylabel("y [mm]")
    ax_g.set_title("(a) desired paths (robot frame; y axis inverted and stretched: the lift points towards the base)")
    ax_v.set_ylabel("speed ‖Ẋ‖ [m/s]")
    ax_v.set_xlabel("time t [s]")
    ax_v.set_ylim(bottom=0.0)
    _xlim_t(ax_v, arts)
    ax_v.set_title("(b) speed: actual (coloured) and desired (grey)")
    ax_a.set_ylabel("acceleration ‖Ẍ‖ [m/s²]")
    ax_a.set_xlabel("time t [s]")
    ax_a.set_ylim(0.0, 1.05 * max(amax))
    ax_a.set_title(f"(c) acceleration norm: peaks {min(amax):.3g}–{max(amax):.3g} m/s²")
    _log_floor(ax_f, vals, decades=7.0)
    ax_f.set_xlim(0.0, fmax)
    ax_f.set_xlabel("frequency f [Hz]")
    ax_f.set_ylabel("PSD of q$_e$ (sum) [µm²/Hz]")
    ax_f.set_title(f"(d) frequency content: Welch PSD of the elastic coordinates, 0–{fmax:g} Hz")
    if by_path:
        cols = [("path (colour and line style)", path_entries), ("marks", extras)]
    else:
        cols = _key_columns(cases, extras)
    _legend_below(fig, cols)
    sub = f"{L.law_label(cases[0])}, " if by_path else ""
    _suptitle(fig, title or _title(f"Varying blend lengths: {sub}{_subtitle(cases)}; path, velocity and "
                                   "frequency behaviour", figure))
    return fig


@_public(_draw_blends_compare, 1)
def fig_sim_blends_compare(sim_artifacts, out, *, law: str | None = "poly7", modal=None, fmax: float = 700.0,
                           figure: str | None = "4.18", title: str | None = None) -> Path:
    """Set 4 (thesis figure 4.18): the d = e = 25 mm Lamé and clothoid blends against the
    extended ones (Lamé e = 175 mm, clothoid e = 44 mm) for one motion law (``law``, default
    poly7; ``None`` keeps every run): (a) the desired paths [mm] with their lengths, (b) speed
    [m/s] and (c) acceleration norm [m/s²] against time, actual over desired, (d) PSD of q_e
    [µm²/Hz] up to ``fmax``; ``modal``: ``modal --along`` artefacts to shade f1, f2."""


# ----------------------------------------------------------------------------- registry
#: Thesis figure id -> function (``SIM_FIGURES["fig_4_4"](set1_artefacts, "f.png")``).
SIM_FIGURES: dict[str, Callable[..., Path]] = {
    "fig_4_3": _with(fig_sim_task_space, figure="4.3"),
    "fig_4_4": _with(fig_sim_torques, figure="4.4"),
    "fig_4_5": _with(fig_sim_elastic, kind="bending", figure="4.5"),
    "fig_4_6": _with(fig_sim_elastic, kind="axial", figure="4.6"),
    "fig_4_7": _with(fig_sim_spectra, figure="4.7"),
    "fig_4_8": _with(fig_sim_error_norms, figure="4.8"),
    "fig_4_10": _with(fig_sim_task_space, figure="4.10"),
    "fig_4_11": _with(fig_sim_torques, figure="4.11"),
    "fig_4_12": _with(fig_sim_elastic, kind="bending", figure="4.12"),
    "fig_4_13": _with(fig_sim_elastic, kind="axial", figure="4.13"),
    "fig_4_14": _with(fig_sim_spectra, fmax=300.0, figure="4.14"),  # 6 kg: nothing above ~250 Hz
    "fig_4_15": _with(fig_sim_error_norms, figure="4.15"),
    "fig_4_16": _with(fig_sim_position, figure="4.16"),
    "fig_4_17": _with(fig_sim_task_space, figure="4.17"),
    "fig_4_18": _with(fig_sim_blends_compare, fmax=300.0, figure="4.18"),
}

#: What each figure id expects (``simulate`` artefacts of ``cases/thesis/matrix.sh simulate SET``).
SIM_FIGURE_INPUTS: dict[str, str] = {
    "fig_4_3": "simulate artefacts of set1.yaml: 3 paths x 4 laws (matrix.sh)",
    "fig_4_4": "simulate artefacts of set1.yaml: 3 paths x 4 laws (matrix.sh)",
    "fig_4_5": "simulate artefacts of set1.yaml (bending, proximal links)",
    "fig_4_6": "simulate artefacts of set1.yaml (tension-compression, distal links)",
    "fig_4_7": "simulate artefacts of set1.yaml; modal= the `modal --along` artefacts of set 1 to shade f1, f2",
    "fig_4_8": "simulate artefacts of set1.yaml",
    "fig_4_10": "simulate artefacts of set2.yaml: 3 paths x 4 laws (matrix.sh)",
    "fig_4_11": "simulate artefacts of set2.yaml",
    "fig_4_12": "simulate artefacts of set2.yaml (bending, proximal links)",
    "fig_4_13": "simulate artefacts of set2.yaml (tension-compression, distal links; thesis caption of 4.13)",
    "fig_4_14": "simulate artefacts of set2.yaml; modal= the `modal --along` artefacts of set 2 to shade f1, f2 "
                "(drawn to 300 Hz: nothing above ~250 Hz with 6 kg)",
    "fig_4_15": "simulate artefacts of set2.yaml",
    "fig_4_16": "simulate artefacts of set3.yaml",
    "fig_4_17": "simulate artefacts of set3.yaml",
    "fig_4_18": "simulate artefacts of set4 (lame, clothoid from set2.yaml; lame_ext, clothoid_ext from set4.yaml; "
                "poly7 drawn); modal= the `modal --along` artefacts of set 2; drawn to 300 Hz",
}
