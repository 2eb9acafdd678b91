"""One function per thesis figure family, drawn from adeptsim artefacts.

Each ``fig_*(artefacts, ..., out)`` writes a PNG (``DPI`` dots per inch) and returns its
path; ``fig_*.draw(artefacts, ...)`` (same arguments, no ``out``) returns the
:class:`~matplotlib.figure.Figure`.  Artefacts may be :class:`~adeptsim.artifacts.Artifact`
objects or paths to ``.h5`` files; legend labels default to what differs among the
artefacts' resolved cases (``case_yaml``).  Units on the axes are those of the stored
datasets, rescaled where a plot reads better (mm for blends).

The figures are built on :class:`matplotlib.figure.Figure` directly (no pyplot state), so
drawing is deterministic and nothing global changes except the backend, which is set to
``Agg`` when pyplot has not been imported yet (a notebook's own backend is left alone).
"""

from __future__ import annotations

import functools
import sys
from pathlib import Path
from typing import Any, Callable, Sequence

import matplotlib

if "matplotlib.pyplot" not in sys.modules:  # pragma: no branch
    matplotlib.use("Agg")

import matplotlib.patches  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from ..artifacts import Artifact, read_artifact  # noqa: E402
from . import _labels as L  # noqa: E402

__all__ = [
    "DPI",
    "FIGURES",
    "FIGURE_INPUTS",
    "fig_blends",
    "fig_profiles",
    "fig_task_space",
    "fig_joint_space",
    "fig_spectra_compare",
    "fig_frequency_map",
    "fig_tool_mass",
    "fig_frequencies_along",
]

DPI = 120
_RC = {
    "font.size": 9.0,
    "axes.titlesize": 9.5,
    "axes.labelsize": 9.0,
    "legend.fontsize": 8.0,
    "legend.framealpha": 0.9,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "figure.titlesize": 11.0,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.6,
    "lines.linewidth": 1.3,
    "savefig.dpi": DPI,
    "figure.dpi": DPI,
    "image.cmap": "viridis",
    "svg.hashsalt": "adeptsim",
}

ArtLike = Any  # Artifact | str | Path


# ----------------------------------------------------------------------------- plumbing
def _load(a: ArtLike, stage: str) -> Artifact:
    if isinstance(a, Artifact):
        if a.stage != stage:
            raise ValueError(f"{a.path}: a '{a.stage}' artefact, expected a '{stage}' artefact")
        return a
    return read_artifact(Path(a), stage)


def _load_all(arts, stage: str) -> list[Artifact]:
    if isinstance(arts, (Artifact, str, Path)):
        arts = [arts]
    out = [_load(a, stage) for a in arts]
    if not out:
        raise ValueError(f"no '{stage}' artefact given")
    return out


def _labels(arts: Sequence[Artifact], labels, **kw) -> list[str]:
    if labels is None:
        return L.auto_labels([L.case_of(a) for a in arts], **kw)
    labels = list(labels)
    if len(labels) != len(arts):
        raise ValueError(f"{len(labels)} labels for {len(arts)} artefacts")
    return [str(s) for s in labels]


def _title(text: str, figure: str | None) -> str:
    return f"{text} — cf. thesis figure {figure}" if figure else text


def _suptitle(fig: Figure, text: str) -> None:
    """Figure title, wrapped to the figure's width (constrained layout does not wrap)."""
    import textwrap

    width = int(fig.get_figwidth() * 12.0)  # ~characters per line at figure.titlesize 11
    fig.suptitle("\n".join(textwrap.wrap(text, width=width, break_long_words=False)))


def _styled(draw: Callable[..., Figure]) -> Callable[..., Figure]:
    @functools.wraps(draw)
    def wrapper(*args, **kwargs):
        with matplotlib.rc_context(_RC):
            return draw(*args, **kwargs)
    return wrapper


def _save(fig: Figure, out) -> Path:
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with matplotlib.rc_context(_RC):
        fig.savefig(out, dpi=DPI, metadata={"Software": None})
    return out


def _public(draw: Callable[..., Figure], out_position: int):
    """Make ``fig_x(*args, out, **kw) -> Path`` from ``draw(*args, **kw) -> Figure``; ``out`` is
    positional argument number ``out_position`` (or the keyword ``out``)."""

    def decorator(stub: Callable) -> Callable:
        @functools.wraps(stub)
        def fig(*args, **kwargs):
            args = list(args)
            if "out" in kwargs:
                out = kwargs.pop("out")
            elif len(args) > out_position:
                out = args.pop(out_position)
            else:
                raise TypeError(f"{stub.__name__}() missing the output path 'out'")
            return _save(draw(*args, **kwargs), out)

        fig.draw = draw  # type: ignore[attr-defined]
        return fig

    return decorator


def _style_for(cases: Sequence[dict], i: int, groups: Sequence[str]) -> dict:
    """Colour by motion law when laws differ, line style by blend when blends differ."""
    c = cases[i]
    st: dict[str, Any] = {}
    st["color"] = L.law_colour(c, i) if "law" in groups else f"C{i % 10}"
    if "blend" in groups:
        st["linestyle"] = L.BLEND_LINESTYLES.get(c["path"]["blend"]["type"], "-")
    return st


def _cycle_polyline(case: dict) -> np.ndarray:
    """The unblended Adept cycle (pick, two corners, place) [m], shape (4, 2)."""
    p = case["path"]
    x0, y0 = (float(v) for v in p["pick"])
    h, Lt = float(p["lift"]), float(p["traverse"])
    return np.array([[x0, y0], [x0, y0 - h], [x0 + Lt, y0 - h], [x0 + Lt, y0]])


# ----------------------------------------------------------------------------- chapter 3: paths
@_styled
def _draw_blends(path_artifacts, labels=None, *, figure: str | None = None, title: str | None = None) -> Figure:
    arts = _load_all(path_artifacts, "path")
    cases = [L.case_of(a) for a in arts]
    groups = L.varying(cases)
    names = _labels(arts, labels, groups=[g for g in groups if g in ("blend", "rays")] or None)
    extended = any(float(c["path"]["blend"]["d"]) != float(c["path"]["blend"]["e"]) for c in cases)
    if figure is None:
        figure = "3.6" if extended else "3.5"
    corner = _cycle_polyline(cases[0])[1]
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

    sharp = _cycle_polyline(cases[0]) * 1e3
    ax_all.plot(sharp[:, 0], sharp[:, 1], color="0.6", ls=(0, (4, 3)), lw=1.0, label="unblended cycle")
    ax_z.plot([0.0, 0.0, zu[1]], [zv[1], 0.0, 0.0], color="0.6", ls=(0, (4, 3)), lw=1.0,
              label="sharp corner")
    for i, (a, c, name) in enumerate(zip(arts, cases, names)):
        st = _style_for(cases, i, ["blend"] if len({x["path"]["blend"]["type"] for x in cases}) > 1 else [])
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
    _suptitle(fig, title or _title(what, figure))
    return fig


@_public(_draw_blends, 1)
def fig_blends(path_artifacts, out, labels=None, *, figure: str | None = None, title: str | None = None) -> Path:
    """Overlay of corner blends (thesis figures 3.5 and 3.6).

    ``path_artifacts``: ``path`` artefacts, e.g. Lamé, clothoid and polar at d = e = 25 mm
    (figure 3.5) or the extended Lamé / clothoid with e = 44.5 mm (figure 3.6; chosen
    automatically when some d != e).  Panels: (a) the whole cycle [mm], (b) zoom on the first
    corner with equal aspect [mm], (c) curvature [1/m] against arc length [mm] through it.
    """


# ----------------------------------------------------------------------------- chapter 3: laws
def _laws_note(arts) -> str:
    tfs = sorted({float(L.case_of(a)["profile"]["cycle_time"]) for a in arts})
    return ", ".join(f"{t:g}" for t in tfs)


@_styled
def _draw_profiles(profile_artifacts, labels=None, *, figure: str | None = "3.7", title: str | None = None) -> Figure:
    arts = _load_all(profile_artifacts, "profile")
    cases = [L.case_of(a) for a in arts]
    groups = L.varying(cases)
    names = _labels(arts, labels, groups=[g for g in groups if g == "law"] or None, default=("law",))
    fig = Figure(figsize=(7.5, 7.6), layout="constrained")
    axs = fig.subplots(3, 1, sharex=True)
    for i, (a, c, name) in enumerate(zip(arts, cases, names)):
        st = _style_for(cases, i, ["law"])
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
    _suptitle(fig, title or _title(f"Motion laws, $t_f$ = {_laws_note(arts)} s", figure))
    return fig


@_public(_draw_profiles, 1)
def fig_profiles(profile_artifacts, out, labels=None, *, figure: str | None = "3.7", title: str | None = None) -> Path:
    """Motion laws s, s' = ds/deta and s'' = d2s/deta2 against eta (thesis figure 3.7).

    Computed from the ``profile`` artefacts as sigma / L, sigma_dot t_f / L and
    sigma_ddot t_f^2 / L (dimensionless), one curve per law."""


_TASK_FIGURES = {"lame": "3.8", "clothoid": "3.9", "polar": "3.10"}
_JOINT_FIGURES = {"lame": "3.11", "clothoid": "3.12", "polar": "3.13"}


def _common_path(cases: Sequence[dict]) -> str:
    kinds = {L.blend_label(c) for c in cases}
    return kinds.pop() if len(kinds) == 1 else "several paths"


@_styled
def _draw_task_space(profile_artifacts, labels=None, *, figure: str | None = None, title: str | None = None) -> Figure:
    arts = _load_all(profile_artifacts, "profile")
    cases = [L.case_of(a) for a in arts]
    groups = L.varying(cases) or ["law"]
    names = _labels(arts, labels, default=("law",))
    if figure is None and len({c["path"]["blend"]["type"] for c in cases}) == 1:
        figure = L.blend_figure(cases[0], _TASK_FIGURES)
    fig = Figure(figsize=(8.0, 6.4), layout="constrained")
    ax_v, ax_a = fig.subplots(2, 1, sharex=True)
    for i, (a, name) in enumerate(zip(arts, names)):
        st = _style_for(cases, i, groups)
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
    _suptitle(fig, title or _title(f"Task-space trajectories on the {_common_path(cases)} path", figure))
    return fig


@_public(_draw_task_space, 1)
def fig_task_space(profile_artifacts, out, labels=None, *, figure: str | None = None, title: str | None = None) -> Path:
    """Speed [m/s] and acceleration norm [m/s^2] against time [s] for the motion laws on one
    path (thesis figures 3.8 Lamé, 3.9 clothoid, 3.10 polar; chosen from the blend type)."""


# ----------------------------------------------------------------------------- chapter 3: joints
_ACT = (0, 2)  # columns of joints/q* holding the actuated q11, q21
_ACT_NAMES = ("11", "21")
_ACT_SIDE = ("left", "right")


def _psd_axes(ax, f, P, fmax, **st):
    m = (f <= fmax) & (P > 0)
    ax.semilogy(f[m], P[m], **st)


def _mark_hz(ax, mark_hz):
    if not mark_hz:
        return
    for k, fk in enumerate(mark_hz):
        ax.axvline(float(fk), color="0.35", ls=(0, (1, 2)), lw=1.0,
                   label="natural frequencies" if k == 0 else None)


def _psd_ylim(ax, arts, col, fmax):
    vals = []
    for a in arts:
        f, P = a["spectrum/f"], a["spectrum/psd_qdd_a"][:, col]
        m = (f <= fmax) & (P > 0)
        vals.append(P[m])
    v = np.concatenate(vals)
    top = float(np.max(v))
    bottom = max(float(np.min(v)), top * 1e-14)
    ax.set_ylim(bottom / 3.0, top * 5.0)


@_styled
def _draw_joint_space(ik_artifacts, labels=None, *, fmax: float = 1000.0, mark_hz: Sequence[float] | None = None,
                      figure: str | None = None, title: str | None = None) -> Figure:
    arts = _load_all(ik_artifacts, "ik")
    cases = [L.case_of(a) for a in arts]
    groups = L.varying(cases) or ["law"]
    names = _labels(arts, labels, default=("law",))
    if figure is None and len({c["path"]["blend"]["type"] for c in cases}) == 1:
        figure = L.blend_figure(cases[0], _JOINT_FIGURES)
    fig = Figure(figsize=(10.5, 8.6), layout="constrained")
    axs = fig.subplots(3, 2)
    for j in range(2):
        axs[0, j].sharex(axs[1, j])
    for k in range(3):  # left and right actuators on the same scales
        axs[k, 1].sharey(axs[k, 0])
    for i, (a, name) in enumerate(zip(arts, names)):
        st = _style_for(cases, i, groups)
        t = a["joints/t"]
        f, P = a["spectrum/f"], a["spectrum/psd_qdd_a"]
        for j, col in enumerate(_ACT):
            lab = name if j == 0 else None
            axs[0, j].plot(t, a["joints/qd"][:, col], label=lab, **st)
            axs[1, j].plot(t, a["joints/qdd"][:, col], label=lab, **st)
            _psd_axes(axs[2, j], f, P[:, j], fmax, label=lab, **st)
    w = arts[0].attrs.get("welch")
    for j in range(2):
        n, side = _ACT_NAMES[j], _ACT_SIDE[j]
        axs[0, j].set_ylabel(rf"$\dot q_{{{n}}}$ [rad/s]")
        axs[1, j].set_ylabel(rf"$\ddot q_{{{n}}}$ [rad/s²]")
        axs[1, j].set_xlabel("time t [s]")
        axs[2, j].set_ylabel(rf"PSD of $\ddot q_{{{n}}}$ [(rad/s²)²/Hz]")
        axs[2, j].set_xlabel("frequency f [Hz]")
        axs[2, j].set_xlim(0.0, fmax)
        axs[0, j].set_title(f"({'ab'[j]}) {side} actuator q{n}: joint rate")
        axs[1, j].set_title(f"({'cd'[j]}) {side} actuator q{n}: joint acceleration")
        axs[2, j].set_title(f"({'ef'[j]}) {side} actuator q{n}: power spectral density")
        _psd_ylim(axs[2, j], arts, j, fmax)
        _mark_hz(axs[2, j], mark_hz)
        for k in (0, 1):
            axs[k, j].set_xlim(float(arts[0]["joints/t"][0]), float(max(a["joints/t"][-1] for a in arts)))
    axs[0, 0].legend(loc="best", fontsize=7.5)
    if mark_hz:
        axs[2, 0].legend(loc="upper right", fontsize=7.5)
    note = ""
    if isinstance(w, str):
        import json

        w = json.loads(w)
    if isinstance(w, dict):
        note = f" (Welch, Hann, {float(w.get('resolution_hz', 0)):g} Hz resolution)"
    _suptitle(fig, title or _title(f"Actuated joint trajectories on the {_common_path(cases)} path and their spectra{note}",
                                 figure))
    return fig


@_public(_draw_joint_space, 1)
def fig_joint_space(ik_artifacts, out, labels=None, *, fmax: float = 1000.0, mark_hz: Sequence[float] | None = None,
                    figure: str | None = None, title: str | None = None) -> Path:
    """Actuated joint rates [rad/s], accelerations [rad/s^2] against time and the PSD of the
    accelerations [(rad/s^2)^2/Hz, log] up to ``fmax`` [Hz], left and right actuators
    (thesis figures 3.11 Lamé, 3.12 clothoid, 3.13 polar).  ``mark_hz``: natural
    frequencies to draw as vertical lines on the spectra."""


def _compare_figure(groups: Sequence[str]) -> tuple[str | None, str]:
    if groups == ["blend"]:
        return "3.14", "geometric paths"
    if groups == ["cycle_time"]:
        return "3.15", "cycle times"
    if groups == ["rays"]:
        return "3.16", "blend lengths"
    return None, ", ".join(groups) or "trajectories"


@_styled
def _draw_spectra_compare(ik_artifacts, labels=None, *, actuators: Sequence[int] = (0,), fmax: float = 1000.0,
                          mark_hz: Sequence[float] | None = None, figure: str | None = None,
                          title: str | None = None) -> Figure:
    arts = _load_all(ik_artifacts, "ik")
    cases = [L.case_of(a) for a in arts]
    groups = L.varying(cases)
    names = _labels(arts, labels)
    auto_fig, what = _compare_figure(groups)
    figure = auto_fig if figure is None else figure
    actuators = list(actuators)
    fig = Figure(figsize=(8.0 + 5.0 * (len(actuators) - 1), 5.2), layout="constrained")
    axs = np.atleast_1d(fig.subplots(1, len(actuators), sharey=True, squeeze=False)[0])
    for i, (a, name) in enumerate(zip(arts, names)):
        st = _style_for(cases, i, groups)
        f, P = a["spectrum/f"], a["spectrum/psd_qdd_a"]
        for ax, j in zip(axs, actuators):
            _psd_axes(ax, f, P[:, j], fmax, label=name, **st)
    common = []
    if "blend" not in groups and "rays" not in groups:
        common.append(L.blend_label(cases[0]))
    elif "blend" not in groups:
        common.append(L.blend_name(cases[0]))
    if "law" not in groups:
        common.append(L.law_label(cases[0]))
    if "cycle_time" not in groups:
        common.append(f"$t_f$ = {float(cases[0]['profile']['cycle_time']):g} s")
    for ax, j in zip(axs, actuators):
        n = _ACT_NAMES[j]
        ax.set_xlim(0.0, fmax)
        _psd_ylim(ax, arts, j, fmax)
        _mark_hz(ax, mark_hz)
        ax.set_xlabel("frequency f [Hz]")
        ax.set_ylabel(rf"PSD of $\ddot q_{{{n}}}$ [(rad/s²)²/Hz]")
        ax.set_title(f"{_ACT_SIDE[j]} actuator q{n}" + (f"; {', '.join(common)}" if common else ""))
        ax.legend(loc="upper right")
    _suptitle(fig, title or _title(f"Spectral content of the actuated joint accelerations for several {what}", figure))
    return fig


@_public(_draw_spectra_compare, 2)
def fig_spectra_compare(ik_artifacts, labels, out, *, actuators: Sequence[int] = (0,), fmax: float = 1000.0,
                        mark_hz: Sequence[float] | None = None, figure: str | None = None,
                        title: str | None = None) -> Path:
    """PSD overlays [(rad/s^2)^2/Hz, log] of the actuated joint accelerations of several ``ik``
    artefacts: paths (thesis figure 3.14), cycle times (3.15) or blend lengths (3.16); the
    figure id is chosen from what differs among the cases.  ``labels=None`` builds them from
    the cases.  ``actuators``: 0 = left q11, 1 = right q21 (the symmetric cycle gives the same
    spectrum for both)."""


# ----------------------------------------------------------------------------- chapter 2: modal maps
_MAP_FIGURES = {0: "2.10", 1: "2.11", 2: "2.12"}


def _robot_marks(ax, case: dict, legend: bool = True, cycle: bool = True):
    a = float(case.get("robot", {}).get("base_offset", 0.1))
    ax.plot([-a, a], [0.0, 0.0], ls="none", marker="^", ms=7, mfc="white", mec="k", mew=1.2,
            label=f"base joints (x = ±{a:g} m)" if legend else None, zorder=6, clip_on=False)
    if cycle and "path" in case:
        p = _cycle_polyline(case)
        ax.plot(p[:, 0], p[:, 1], color="w", lw=2.6, zorder=6, solid_capstyle="round")
        ax.plot(p[:, 0], p[:, 1], color="crimson", lw=1.2, zorder=7,
                label="Adept cycle of the case" if legend else None)


def _map_levels(F: np.ndarray, n: int = 21) -> np.ndarray:
    lo, hi = np.nanpercentile(F, [0.5, 99.5])
    from matplotlib.ticker import MaxNLocator

    lev = MaxNLocator(nbins=n, steps=[1, 2, 2.5, 5, 10]).tick_values(lo, hi)
    return lev


def _draw_map(fig, ax, art, mode, levels=None, colorbar="vertical", legend=True, cb_label=None, n_lines=6):
    x, y = art["grid/x"], art["grid/y"]
    F = np.asarray(art["grid/frequencies"][..., mode], dtype=float)
    lev = _map_levels(F) if levels is None else levels
    cs = ax.contourf(x, y, F, levels=lev, extend="both")
    major = lev[1:-1:max(1, len(lev) // n_lines)]
    cl = ax.contour(x, y, F, levels=major, colors="k", linewidths=0.5, alpha=0.6)
    ax.clabel(cl, fmt="%g", fontsize=6.5, inline=True)
    _robot_marks(ax, L.case_of(art), legend=legend)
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


@_styled
def _draw_frequency_map(modal_grid_artifact, mode: int = 0, *, figure: str | None = None,
                        title: str | None = None) -> Figure:
    art = _load(modal_grid_artifact, "modal")
    if "grid/frequencies" not in art.datasets:
        raise ValueError(f"{art.path}: not a workspace-grid modal artefact (run `adeptsim modal CASE --grid N`)")
    nk = art["grid/frequencies"].shape[-1]
    if not 0 <= mode < nk:
        raise ValueError(f"mode {mode} out of range 0..{nk - 1}")
    figure = _MAP_FIGURES.get(mode) if figure is None else figure
    m = float(art.summary.get("tool_mass", 0.0))
    fig = Figure(figsize=(8.2, 5.4), layout="constrained")
    ax = fig.add_subplot()
    _draw_map(fig, ax, art, mode)
    F = art["grid/frequencies"][..., mode]
    n = int(np.isfinite(F).sum())
    ax.set_title(f"white: out of reach or within the singularity margin; {n} reachable grid points; "
                 f"median {np.nanmedian(F):.4g} Hz", fontsize=8)
    ax.legend(loc="upper right", fontsize=7.5)
    _suptitle(fig, title or _title(f"Natural frequency $f_{mode + 1}$ over the workspace, tool mass {m:g} kg", figure))
    return fig


def fig_frequency_map(modal_grid_artifact, out, mode: int = 0, *, figure: str | None = None,
                      title: str | None = None) -> Path:
    """Filled contour map of f_{mode+1} [Hz] over the reachable workspace [m] from a ``modal
    --grid`` artefact, colourbar in Hz, base joints and the case's Adept cycle marked, equal
    aspect (thesis figures 2.10, 2.11, 2.12 for mode = 0, 1, 2)."""
    return _save(_draw_frequency_map(modal_grid_artifact, mode, figure=figure, title=title), out)


fig_frequency_map.draw = _draw_frequency_map  # type: ignore[attr-defined]


@_styled
def _draw_tool_mass(modal_grid_artifacts, labels=None, *, mode: int = 0, figure: str | None = "2.13",
                    title: str | None = None) -> Figure:
    arts = _load_all(modal_grid_artifacts, "modal")
    arts = sorted(arts, key=lambda a: float(a.summary.get("tool_mass", 0.0))) if labels is None else arts
    masses = [float(a.summary.get("tool_mass", 0.0)) for a in arts]
    names = list(labels) if labels is not None else [f"$m_{{tool}}$ = {m:g} kg" for m in masses]
    n = len(arts)
    fig = Figure(figsize=(max(9.0, 3.1 * n), 5.8), layout="constrained")
    gs = fig.add_gridspec(2, n, height_ratios=[1.0, 1.0])
    all_f = []
    for i, (a, name) in enumerate(zip(arts, names)):
        ax = fig.add_subplot(gs[0, i])
        _draw_map(fig, ax, a, mode, colorbar="horizontal", legend=False, cb_label=f"$f_{mode + 1}$ [Hz]",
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
    _suptitle(fig, title or _title(f"Effect of the tool mass on $f_{mode + 1}$ over the workspace "
                                   "(maps: own colour scale each; white: out of reach)", figure))
    return fig


@_public(_draw_tool_mass, 1)
def fig_tool_mass(modal_grid_artifacts, out, labels=None, *, mode: int = 0, figure: str | None = "2.13",
                  title: str | None = None) -> Path:
    """Effect of the tool mass on f1 (thesis figure 2.13) from ``modal --grid`` artefacts made
    with ``--tool-mass`` 0, 1, 10, 100 kg: one f1 map per mass (each with its own colour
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


@_styled
def _draw_frequencies_along(modal_along_artifacts, labels=None, *, figure: str | None = None,
                            title: str | None = None) -> Figure:
    arts = _load_all(modal_along_artifacts, "modal")
    for a in arts:
        if "along/frequencies" not in a.datasets:
            raise ValueError(f"{a.path}: not an along-the-cycle modal artefact (run `adeptsim modal CASE --along`)")
    cases = [L.case_of(a) for a in arts]
    groups = L.varying(cases)
    names = _labels(arts, labels, default=("blend",))
    figure = _along_figure(cases) if figure is None else figure
    nk = arts[0]["along/frequencies"].shape[1]
    fig = Figure(figsize=(8.0, 2.35 * nk + 0.9), layout="constrained")
    axs = np.atleast_1d(fig.subplots(nk, 1, sharex=True))
    blends = len({c["path"]["blend"]["type"] for c in cases}) > 1
    for i, (a, c, name) in enumerate(zip(arts, cases, names)):
        st = _style_for(cases, i, list(groups) + (["blend"] if blends else []))
        st.setdefault("linestyle", L.BLEND_LINESTYLES.get(c["path"]["blend"]["type"], "-"))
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
        sub.append(L.law_label(c0))
    if "cycle_time" not in groups:
        sub.append(f"$t_f$ = {float(c0['profile']['cycle_time']):g} s")
    axs[0].set_title(", ".join(sub))
    _suptitle(fig, title or _title("First natural frequencies along the Adept cycle", figure))
    return fig


@_public(_draw_frequencies_along, 2)
def fig_frequencies_along(modal_along_artifacts, labels, out, *, figure: str | None = None,
                          title: str | None = None) -> Path:
    """f1, f2, f3 [Hz] against time [s] along the cycle from ``modal --along`` artefacts, one
    stacked panel per frequency, line style per blend as in the thesis (- Lamé, -- clothoid,
    ... polar); legends give mean +- half range (thesis figures 4.2, 100 g, and 4.9, 6 kg,
    chosen from the payload).  ``labels=None`` builds them from the cases."""


# ----------------------------------------------------------------------------- registry
def _with(fn: Callable, **preset) -> Callable:
    """``fn`` with keyword arguments preset (a figure id, a mode); still takes them explicitly."""

    @functools.wraps(fn)
    def wrapped(*args, **kwargs):
        return fn(*args, **{**preset, **kwargs})

    wrapped.draw = functools.partial(fn.draw, **{k: v for k, v in preset.items()})  # type: ignore[attr-defined]
    return wrapped


#: Thesis figure id -> function (``FIGURES["fig_2_11"](grid_artefact, "f2.png")``).
FIGURES: dict[str, Callable[..., Path]] = {
    "fig_2_10": _with(fig_frequency_map, mode=0, figure="2.10"),
    "fig_2_11": _with(fig_frequency_map, mode=1, figure="2.11"),
    "fig_2_12": _with(fig_frequency_map, mode=2, figure="2.12"),
    "fig_2_13": _with(fig_tool_mass, figure="2.13"),
    "fig_3_5": _with(fig_blends, figure="3.5"),
    "fig_3_6": _with(fig_blends, figure="3.6"),
    "fig_3_7": _with(fig_profiles, figure="3.7"),
    "fig_3_8": _with(fig_task_space, figure="3.8"),
    "fig_3_9": _with(fig_task_space, figure="3.9"),
    "fig_3_10": _with(fig_task_space, figure="3.10"),
    "fig_3_11": _with(fig_joint_space, figure="3.11"),
    "fig_3_12": _with(fig_joint_space, figure="3.12"),
    "fig_3_13": _with(fig_joint_space, figure="3.13"),
    "fig_3_14": _with(fig_spectra_compare, figure="3.14"),
    "fig_3_15": _with(fig_spectra_compare, figure="3.15"),
    "fig_3_16": _with(fig_spectra_compare, figure="3.16"),
    "fig_4_2": _with(fig_frequencies_along, figure="4.2"),
    "fig_4_9": _with(fig_frequencies_along, figure="4.9"),
}

#: What each figure id expects (stage of the artefacts and the runs that make them).
FIGURE_INPUTS: dict[str, str] = {
    "fig_2_10": "one `modal --grid N` artefact (mode 0)",
    "fig_2_11": "one `modal --grid N` artefact (mode 1)",
    "fig_2_12": "one `modal --grid N` artefact (mode 2)",
    "fig_2_13": "`modal --grid N --tool-mass M` artefacts for M = 0, 1, 10, 100 kg",
    "fig_3_5": "path artefacts: lame, clothoid, polar with d = e = 25 mm",
    "fig_3_6": "path artefacts: lame and clothoid with d = 25 mm, e = 44.5 mm (clothoid: e <= 44.49 mm)",
    "fig_3_7": "profile artefacts: poly7, bangbang, trapezoid 1/4, trapezoid 1/8 at t_f = 1 s",
    "fig_3_8": "profile artefacts: the 4 laws on the Lamé path (matrix.sh)",
    "fig_3_9": "profile artefacts: the 4 laws on the clothoid path (matrix.sh)",
    "fig_3_10": "profile artefacts: the 4 laws on the polar path (matrix.sh)",
    "fig_3_11": "ik artefacts: the 4 laws on the Lamé path (matrix.sh)",
    "fig_3_12": "ik artefacts: the 4 laws on the clothoid path (matrix.sh)",
    "fig_3_13": "ik artefacts: the 4 laws on the polar path (matrix.sh)",
    "fig_3_14": "ik artefacts: poly7 on lame, clothoid, polar (t_f = 1 s)",
    "fig_3_15": "ik artefacts: poly7 Lamé at t_f = 1, 0.5, 0.25 s",
    "fig_3_16": "ik artefacts: poly7 Lamé with d = e = 25, 12.5, 6.25 mm (the thesis prints 6.125)",
    "fig_4_2": "`modal --along` artefacts of set1 (0.1 kg) for lame, clothoid, polar",
    "fig_4_9": "`modal --along` artefacts of set2 (6 kg) for lame, clothoid, polar",
}
