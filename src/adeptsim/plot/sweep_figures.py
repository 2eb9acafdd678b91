"""Figures of a sweep table (``sweep.h5``): a metric over two swept keys as a heat map, and a
metric against one key with one line per motion law.

Only ``ok`` rows are drawn.  Rows that share the plotted keys but differ in another swept key
are averaged, and the figure's title says so.  A metric is drawn in the unit it reads best in
(:func:`display_unit`: lengths in µm or mm, times in ms below a second), so the colour bar,
the cell values and the axes show numbers such as 13.7 µm rather than 1.37e-05 m.
matplotlib is imported here only.
"""

from __future__ import annotations

from ..atomic import atomic_path

import re
from pathlib import Path

import numpy as np

from ..errors import InputError
from .style import LAW_NAMES, length_unit

#: Unit of a ``--json`` metric from the suffix of its name (the JSON keys carry their unit).
_SUFFIX_UNITS = (("_rad_s2", "rad/s²"), ("_rad_s", "rad/s"), ("_m_s2", "m/s²"), ("_m_s", "m/s"),
                 ("_nm", "N m"), ("_hz", "Hz"), ("_kg", "kg"), ("_m", "m"), ("_s", "s"))
_SIDES = {"0": "left", "1": "right"}


def metric_label(name: str, unit: str | None = None) -> str:
    """A table column as an axis label: ``max_torque_nm_0`` -> ``max torque, left [N m]``,
    ``frequencies_hz_0_1`` -> ``frequency f2, point 1 [Hz]``; ``unit`` replaces the column's
    SI unit (the display unit of :func:`display_unit`)."""
    if unit is not None:
        return re.sub(r"\[[^\]]*\]$", f"[{unit}]", metric_label(name))
    m = re.fullmatch(r"frequencies_hz_(\d+)_(\d+)", name)
    if m:
        return f"frequency f{int(m.group(2)) + 1}, point {int(m.group(1)) + 1} [Hz]"
    base, part = name, ""
    m = re.fullmatch(r"(.+?)_(\d+)", name)
    if m:
        base, i = m.group(1), m.group(2)
        if "torque" in base or "joint" in base:
            part = _SIDES.get(i, f"#{i}")
        elif "terminal" in base or base.startswith("deflection"):
            part = {"0": "x", "1": "y"}.get(i, f"#{i}")
        else:
            part = f"#{int(i) + 1}"
    for suffix, unit in _SUFFIX_UNITS:
        if base.endswith(suffix):
            words = base[: -len(suffix)].replace("_", " ")
            return f"{words}{', ' + part if part else ''} [{unit}]"
    return base.replace("_", " ") + (f", {part}" if part else "")


def display_unit(name: str, values) -> tuple[float, str | None]:
    """``(scale, unit)`` in which the metric column ``name`` reads best, given its ``values``
    (SI): lengths in µm below 2 mm, else mm; times in ms below 1 s; angles in mrad below
    0.1 rad; any other unit as it is (``unit`` None: the column has no unit)."""
    si = re.search(r"\[([^\]]*)\]$", metric_label(name))
    v = np.abs(np.asarray(values, dtype=float))
    big = float(np.max(v[np.isfinite(v)])) if np.isfinite(v).any() else 0.0
    if si is None:
        return 1.0, None
    if si.group(1) == "m":
        return length_unit(big)
    if si.group(1) == "s" and big < 1.0:
        return 1e3, "ms"
    if si.group(1) == "rad" and big < 0.1:
        return 1e3, "mrad"
    return 1.0, si.group(1)


def plain_number(v: float) -> str:
    """Three significant digits, never as a power of ten: ``13.7``, ``0.0123``, ``1230``."""
    return np.format_float_positional(float(v), precision=3, fractional=False, trim="-")


def _tick_text(v) -> str:
    return plain_number(v) if isinstance(v, float) else str(v)


def key_label(key: str) -> str:
    """A dotted case key with the unit its schema description gives (``payload [kg]``)."""
    from ..spec import Case
    from ..spec.sweep import _model_of

    model, info = Case, None
    for part in key.split("."):
        if model is None or part not in model.model_fields:
            return key
        info = model.model_fields[part]
        model = _model_of(info.annotation)
    m = re.search(r"\[([^\]]+)\]", (info.description or "") if info else "")
    return f"{key} [{m.group(1)}]" if m else key


def check_plot_keys(key_names: list[str], key_x: str, key_y: str) -> None:
    for opt, k in (("--plot KEY_X", key_x), ("--plot KEY_Y", key_y)):
        if k not in key_names:
            raise InputError(opt, f"'{k}' is not a swept key; swept: {', '.join(key_names)}")
    if key_x == key_y:
        raise InputError("--plot", "KEY_X and KEY_Y must be two different swept keys")


def _values(col) -> list:
    """Distinct values of a column in their natural order (numbers sorted, text as first seen)."""
    vals = list(dict.fromkeys(col.tolist()))
    if all(isinstance(v, (int, float)) for v in vals):
        return sorted(vals)
    return vals


def _read(h5: Path, needed: list[str], metric: str):
    from ..study.sweep_table import read_h5

    cols, data = read_h5(h5)
    if metric not in cols:
        numeric = [c for c in cols if data[c].dtype.kind in "fi" and c not in ("case", "wall_time_s")]
        raise InputError("--plot METRIC", f"'{metric}' is not a column of {h5}; metrics: {', '.join(numeric)}")
    if data[metric].dtype.kind not in "fi":
        raise InputError("--plot METRIC", f"'{metric}' is not a numeric column of {h5}")
    ok = data["status"] == "ok"
    return cols, {c: data[c][ok] for c in needed + [metric]}


def grid_mean(x, y, v):
    """``(xs, ys, Z, counts)``: the distinct values of ``x`` and ``y`` and the mean of the finite
    ``v`` in each cell (``Z[i, j]`` at ``ys[i]``, ``xs[j]``; NaN where none)."""
    xs, ys = _values(np.asarray(x)), _values(np.asarray(y))
    total = np.zeros((len(ys), len(xs)))
    counts = np.zeros_like(total)
    for a, b, val in zip(np.asarray(x).tolist(), np.asarray(y).tolist(), np.asarray(v, float)):
        if np.isfinite(val):
            total[ys.index(b), xs.index(a)] += val
            counts[ys.index(b), xs.index(a)] += 1
    with np.errstate(invalid="ignore"):
        return xs, ys, np.where(counts > 0, total / np.maximum(counts, 1), np.nan), counts


def heatmap(h5: Path, key_x: str, key_y: str, metric: str, target: Path) -> Path:
    """``metric`` on the grid of ``key_x`` x ``key_y``: one panel per motion law when the law is
    swept (and not a plotted key), the mean over any other swept key; one colour scale."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    law_key = "profile.law"
    cols, _ = _read(h5, [key_x, key_y], metric)
    by_law = law_key in cols and law_key not in (key_x, key_y)
    _, d = _read(h5, [key_x, key_y] + ([law_key] if by_law else []), metric)
    laws = _values(d[law_key])[:4] if by_law else [None]
    grids = []
    for law in laws:
        sel = np.ones(len(d[metric]), bool) if law is None else (d[law_key] == law)
        grids.append(grid_mean(d[key_x][sel], d[key_y][sel], d[metric][sel]))
    xs, ys = _values(d[key_x]), _values(d[key_y])
    finite = np.concatenate([g[2][np.isfinite(g[2])] for g in grids])
    scale, unit = display_unit(metric, finite)
    grids = [(gx, gy, Z * scale, counts) for gx, gy, Z, counts in grids]
    finite = finite * scale
    lo, hi = (finite.min(), finite.max()) if finite.size else (0.0, 1.0)
    w = 1.0 + 0.8 * max(len(xs), 4)
    fig, axes = plt.subplots(1, len(laws), figsize=(1.2 + w * len(laws), 1.6 + 0.55 * max(len(ys), 3)),
                             squeeze=False, sharey=True, layout="constrained")
    averaged = False
    for ax, law, (gx, gy, Z, counts) in zip(axes[0], laws, grids):
        # place each panel's cells on the common axes (a law may lack some values)
        full = np.full((len(ys), len(xs)), np.nan)
        for a, xv in enumerate(gx):
            for b, yv in enumerate(gy):
                full[ys.index(yv), xs.index(xv)] = Z[b, a]
        averaged |= counts.max() > 1
        im = ax.imshow(full, origin="lower", aspect="auto", cmap="viridis", vmin=lo, vmax=hi)
        ax.set_xticks(range(len(xs)), [_tick_text(v) for v in xs])
        ax.set_yticks(range(len(ys)), [_tick_text(v) for v in ys])
        ax.set_xlabel(key_label(key_x))
        if law is not None:
            ax.set_title(LAW_NAMES.get(str(law), str(law)), fontsize=9)
        if len(xs) * len(ys) <= 80:
            mid = 0.5 * (lo + hi)
            for a in range(len(ys)):
                for b in range(len(xs)):
                    v = full[a, b]
                    ax.text(b, a, plain_number(v) if np.isfinite(v) else "no result", ha="center", va="center",
                            fontsize=7, color=("black" if v > mid else "white") if np.isfinite(v) else "red")
    axes[0][0].set_ylabel(key_label(key_y))
    bar = fig.colorbar(im, ax=list(axes[0]), label=metric_label(metric, unit))
    bar.formatter.set_useOffset(False)
    bar.update_ticks()
    fig.suptitle(metric_label(metric, unit) + (" (mean over the other swept keys)" if averaged else ""), fontsize=10)
    return _save(fig, target)


def lines_per_law(h5: Path, key_x: str, metric: str, target: Path, key_panel: str | None = None) -> Path:
    """``metric`` against ``key_x``, one line per motion law; one panel per value of
    ``key_panel`` (at most 4, evenly chosen); the mean over any other swept key."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    law_key = "profile.law"
    cols, _ = _read(h5, [key_x], metric)
    needed = [key_x] + [k for k in (law_key, key_panel) if k and k in cols and k != key_x]
    _, d = _read(h5, needed, metric)
    n = len(d[metric])
    laws = d[law_key] if law_key in d else np.asarray(["(base law)"] * n, dtype=object)
    panel_vals = _values(d[key_panel]) if key_panel in d else [None]
    if len(panel_vals) > 4:
        panel_vals = [panel_vals[i] for i in np.linspace(0, len(panel_vals) - 1, 4).round().astype(int)]
    xs = _values(d[key_x])
    numeric_x = all(isinstance(v, (int, float)) for v in xs)
    scale, unit = display_unit(metric, d[metric])
    fig, axes = plt.subplots(1, len(panel_vals), figsize=(0.6 + 3.6 * len(panel_vals), 3.8), squeeze=False,
                             sharey=True)
    averaged = False
    for ax, pv in zip(axes[0], panel_vals):
        in_panel = np.ones(n, bool) if pv is None else (d[key_panel] == pv)
        for k, law in enumerate(_values(laws)):
            sel = in_panel & (laws == law)
            ys = []
            for x in xs:
                v = d[metric][sel & (d[key_x] == x)]
                v = v[np.isfinite(v)]
                averaged |= v.size > 1
                ys.append(v.mean() * scale if v.size else np.nan)
            pos = xs if numeric_x else list(range(len(xs)))
            ax.plot(pos, ys, marker="o", color=f"C{k}", label=LAW_NAMES.get(str(law), str(law)))
        if not numeric_x:
            ax.set_xticks(range(len(xs)), [str(v) for v in xs])
        ax.set_xlabel(key_label(key_x))
        ax.yaxis.get_major_formatter().set_useOffset(False)
        ax.grid(True, alpha=0.3)
        if pv is not None:
            ax.set_title(f"{key_label(key_panel).split(' [')[0]} = {plain_number(pv)}" if isinstance(pv, float)
                         else f"{key_panel} = {pv}", fontsize=9)
    axes[0][0].set_ylabel(metric_label(metric, unit))
    if law_key in d:
        axes[0][-1].legend(title="motion law", fontsize=8)
    fig.suptitle(f"{metric_label(metric, unit)} against {key_x}" + (" (mean over the other swept keys)" if averaged else ""),
                 fontsize=10)
    fig.tight_layout()
    return _save(fig, target)


def _save(fig, target: Path) -> Path:
    """Write the PNG under a temporary name, then rename (no partial figure)."""
    import matplotlib.pyplot as plt

    target = Path(target)
    try:
        with atomic_path(target) as tmp:
            fig.savefig(tmp, dpi=130, format="png")
    finally:
        plt.close(fig)
    return target


def draw_sweep_figures(h5: Path, key_x: str, key_y: str, metric: str, out_dir: Path) -> list[Path]:
    """The heat map over (key_x, key_y) and the lines against key_x per law, as PNG in ``out_dir``."""
    safe = re.sub(r"[^A-Za-z0-9._-]+", "_", metric)
    return [heatmap(h5, key_x, key_y, metric, Path(out_dir) / f"heatmap_{safe}_{key_x}_{key_y}.png"),
            lines_per_law(h5, key_x, metric, Path(out_dir) / f"lines_{safe}_{key_x}.png", key_panel=key_y)]
