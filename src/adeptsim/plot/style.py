"""The style of every adeptsim figure: matplotlib settings, colours and line styles, units, axis
helpers and the labels and thesis figure ids derived from an artefact's resolved case.

Every artefact stores the fully resolved case as YAML (root attribute ``case_yaml``); the
labels are built from it, so a figure never relies on file names.

The figures are built on :class:`matplotlib.figure.Figure` directly (no pyplot state) inside
:func:`styled`, so drawing is deterministic and nothing global changes except the backend,
which is set to ``Agg`` when pyplot has not been imported yet (a notebook's own backend is
left alone).
"""

from __future__ import annotations

import functools
import sys
import textwrap
from fractions import Fraction
from typing import Any, Callable, Iterable, Sequence

import matplotlib

if "matplotlib.pyplot" not in sys.modules:  # pragma: no branch
    matplotlib.use("Agg")

import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from ..artifacts import case_data  # noqa: E402

# ----------------------------------------------------------------------------- matplotlib settings
DPI = 120
RC = {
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


def styled(draw: Callable[..., Figure]) -> Callable[..., Figure]:
    """``draw`` run under the figures' matplotlib settings (:data:`RC`)."""

    @functools.wraps(draw)
    def wrapper(*args, **kwargs):
        with matplotlib.rc_context(RC):
            return draw(*args, **kwargs)
    return wrapper


# ----------------------------------------------------------------------------- colours and line styles
BLEND_NAMES = {"lame": "Lamé", "clothoid": "Clothoid pair", "polar": "Polar polynomial",
               "sharp": "Sharp corner"}
LAW_NAMES = {"poly7": "7th-degree polynomial", "bangbang": "Bang-bang", "trapezoid": "Trapezoidal",
             "jerk_limited": "Jerk-limited", "time_optimal": "Time-optimal (rigid)",
             "elastic_optimal": "Elastic-optimal"}
#: Thesis line styles for the three blends (caption of figures 4.2 and 4.9: - Lamé, -- Clothoid, ... Polar).
BLEND_LINESTYLES = {"lame": "-", "clothoid": "--", "polar": ":", "sharp": "-."}
#: One colour per motion law, kept across figures.
LAW_COLOURS = {("poly7", None): "C0", ("bangbang", None): "C1", ("trapezoid", 0.25): "C2",
               ("trapezoid", 0.125): "C3"}
#: Line styles of the extended blends of simulation set 4 (the d = e blends keep BLEND_LINESTYLES).
EXT_LINESTYLES = {"lame": "-.", "clothoid": (0, (7, 1.5, 1, 1.5, 1, 1.5)), "polar": (0, (1, 3)),
                  "sharp": (0, (3, 3))}
#: Order of the blends in legends and draw order.
BLEND_ORDER = ("lame", "clothoid", "polar", "sharp")

RUN_LW = 0.8  # line width of the superposed simulation runs
#: The desired motion: a wide grey line under the coloured actual motion.
DESIRED = {"color": "0.55", "lw": 2.6, "alpha": 0.45, "solid_capstyle": "butt", "zorder": 1}
#: The end of the motion t_f, the hold window after it and the settle band.
TF_LINE = {"color": "k", "ls": (0, (5, 2)), "lw": 0.9, "zorder": 4}
HOLD_SPAN = {"color": "0.5", "alpha": 0.08, "lw": 0, "zorder": 0}
#: The hold window in the figure of one run (``adeptsim plot``), a shade darker.
HOLD_SPAN_ONE_RUN = {"color": "0.5", "alpha": 0.10, "lw": 0, "zorder": 0}
SETTLE_SPAN = {"color": "tab:purple", "alpha": 0.13, "lw": 0, "zorder": 0}
#: Shading of the natural-frequency bands f1, f2, f3 along the cycle.
BAND_COLOURS = ("tab:olive", "tab:cyan", "tab:pink")


# ----------------------------------------------------------------------------- units and axes
def length_unit(max_m: float) -> tuple[float, str]:
    """Scale and unit for a length: µm below 2 mm, else mm."""
    return (1e6, "µm") if max_m < 2e-3 else (1e3, "mm")


def plain_log_ticks(ax) -> None:
    """Tick labels of a log y axis as plain numbers (200, 500, 1000), not powers of ten."""
    from matplotlib.ticker import FuncFormatter

    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.yaxis.set_minor_formatter(FuncFormatter(lambda v, _: f"{v:g}" if f"{v:g}"[0] in "25" else ""))


def log_floor(ax, values: Sequence[np.ndarray], decades: float = 4.0) -> None:
    """Log y axis from ``decades`` below the largest of ``values`` to 2.5 times it."""
    top = max(float(np.max(v)) for v in values if v.size)
    ax.set_ylim(top * 10.0 ** (-decades), top * 2.5)


def thesis_title(text: str, figure: str | None) -> str:
    return f"{text} — cf. thesis figure {figure}" if figure else text


def suptitle(fig: Figure, text: str) -> None:
    """Figure title, wrapped to the figure's width (constrained layout does not wrap)."""
    width = int(fig.get_figwidth() * 12.0)  # ~characters per line at figure.titlesize 11
    fig.suptitle("\n".join(textwrap.wrap(text, width=width, break_long_words=False)))


# ----------------------------------------------------------------------------- labels from the case
def case_of(art) -> dict:
    """The resolved case of an artefact as a dict."""
    return case_data(art.case_yaml)


def _flatten(d: dict, prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = tuple(v) if isinstance(v, list) else v
    return out


def fraction(x: float) -> str:
    """0.25 -> '1/4'; values that are not simple fractions keep their decimal form."""
    fr = Fraction(float(x)).limit_denominator(64)
    if abs(float(fr) - float(x)) < 1e-9 and fr.denominator > 1:
        return f"{fr.numerator}/{fr.denominator}"
    return f"{float(x):g}"


def mm(x: float) -> str:
    return f"{float(x) * 1e3:.4g}"


def accel_fraction(case: dict) -> float | None:
    prof = case.get("profile", {})
    if prof.get("law") != "trapezoid":
        return None
    return float(prof["accel_fraction"])  # the schema writes the law's default into the case


def law_label(case: dict) -> str:
    law = case.get("profile", {}).get("law", "?")
    name = LAW_NAMES.get(law, law)
    tau = accel_fraction(case)
    return f"{name} τ = {fraction(tau)}" if tau is not None else name


def blend_name(case: dict) -> str:
    b = case.get("path", {}).get("blend", {})
    t = b.get("type", "?")
    name = BLEND_NAMES.get(t, t)
    if t == "lame" and float(b.get("degree", 3.0)) != 3.0:
        name += f" (m = {float(b['degree']):g})"
    return name


def rays_label(case: dict) -> str:
    b = case.get("path", {}).get("blend", {})
    if b.get("type") == "sharp":
        return ""
    d, e = float(b.get("d", 0.0)), float(b.get("e", 0.0))
    return f"d = e = {mm(d)} mm" if d == e else f"d = {mm(d)} mm, e = {mm(e)} mm"


def blend_label(case: dict, rays: bool = True) -> str:
    r = rays_label(case) if rays else ""
    return f"{blend_name(case)} ({r})" if r else blend_name(case)


def common_path(cases: Sequence[dict]) -> str:
    """The blend label shared by ``cases``, or "several paths"."""
    kinds = {blend_label(c) for c in cases}
    return kinds.pop() if len(kinds) == 1 else "several paths"


def _group(key: str) -> str:
    if key in ("path.blend.type", "path.blend.degree"):
        return "blend"
    if key in ("path.blend.d", "path.blend.e"):
        return "rays"
    if key in ("profile.law", "profile.accel_fraction"):
        return "law"
    if key == "profile.cycle_time":
        return "cycle_time"
    if key == "payload":
        return "payload"
    return key


#: Keys that never make a legend entry (bookkeeping, not physics).
_IGNORED = {"name", "sampling.rate"}


def varying(cases: Sequence[dict]) -> list[str]:
    """Groups of case keys ('blend', 'rays', 'law', 'cycle_time', 'payload' or a dotted key) whose
    values differ among ``cases``, in a fixed order."""
    flats = [_flatten(c) for c in cases]
    keys = sorted(set().union(*flats)) if flats else []
    groups: list[str] = []
    for k in keys:
        if k in _IGNORED:
            continue
        vals = {repr(f.get(k)) for f in flats}
        if len(vals) > 1:
            g = _group(k)
            if g not in groups:
                groups.append(g)
    order = ["blend", "rays", "law", "cycle_time", "payload"]
    return sorted(groups, key=lambda g: (order.index(g) if g in order else len(order), g))


def part_label(case: dict, group: str) -> str:
    if group == "blend":
        return blend_name(case)
    if group == "rays":
        return rays_label(case)
    if group == "law":
        return law_label(case)
    if group == "cycle_time":
        return f"$t_f$ = {float(case['profile']['cycle_time']):g} s"
    if group == "payload":
        return f"m = {float(case.get('payload', 0.0)):g} kg"
    flat = _flatten(case)
    return f"{group} = {flat.get(group)}"


def auto_labels(cases: Sequence[dict], groups: Iterable[str] | None = None,
                default: Sequence[str] = ("blend", "law")) -> list[str]:
    """One label per case naming what differs among them (``default`` parts when nothing does)."""
    groups = list(groups) if groups is not None else varying(cases)
    if not groups:
        groups = list(default)
    if "blend" in groups and "rays" in groups:
        groups = [g for g in groups if g != "rays"]
        return [", ".join([blend_label(c)] + [part_label(c, g) for g in groups if g != "blend"]) for c in cases]
    return [", ".join(part_label(c, g) for g in groups) for c in cases]


def law_colour(case: dict, index: int) -> str:
    law = case.get("profile", {}).get("law")
    return LAW_COLOURS.get((law, accel_fraction(case)), f"C{4 + index % 6}")


def style_for(cases: Sequence[dict], i: int, groups: Sequence[str]) -> dict:
    """Colour by motion law when laws differ, line style by blend when blends differ."""
    c = cases[i]
    st: dict[str, Any] = {}
    st["color"] = law_colour(c, i) if "law" in groups else f"C{i % 10}"
    if "blend" in groups:
        st["linestyle"] = BLEND_LINESTYLES.get(c["path"]["blend"]["type"], "-")
    return st


def blend_figure(case: dict, table: dict[str, str]) -> str | None:
    """Thesis figure id for the blend type of ``case`` from ``table`` (type -> id)."""
    return table.get(case.get("path", {}).get("blend", {}).get("type"))
