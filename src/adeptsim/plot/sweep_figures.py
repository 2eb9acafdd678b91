"""Figures of a sweep table (``sweep.h5``): a metric over two swept keys as a heat map, and a
metric against one key with one line per motion law.

Only ``ok`` rows are drawn.  Rows that share the plotted keys but differ in another swept key
are averaged, and the figure's title says so.  matplotlib is imported here only.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ..errors import InputError
from ._labels import LAW_NAMES

#: Unit of a ``--json`` metric from the suffix of its name (the JSON keys carry their unit).
_SUFFIX_UNITS = (("_rad_s2", "rad/s²"), ("_rad_s", "rad/s"), ("_m_s2", "m/s²"), ("_m_s", "m/s"),
                 ("_nm", "N m"), ("_hz", "Hz"), ("_kg", "kg"), ("_m", "m"), ("_s", "s"))
_SIDES = {"0": "left", "1": "right"}


def metric_label(name: str) -> str:
    """``max_torque_nm_0`` -> ``max torque, left [N m]``."""
    base, side = name, ""
    m = re.fullmatch(r"(.+?)_(\d+)", name)
    if m:
        base, side = m.group(1), _SIDES.get(m.group(2), f"#{m.group(2)}")
    for suffix, unit in _SUFFIX_UNITS:
        if base.endswith(suffix):
            words = base[: -len(suffix)].replace("_", " ")
            return f"{words}{', ' + side if side else ''} [{unit}]"
    return base.replace("_", " ") + (f", {side}" if side else "")


def key_label(key: str) -> str:
    """A dotted case key with the unit its schema description gives (``payload [kg]``)."""
    from ..spec import Case
    from ..study.sweep_spec import _model_of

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


def heatmap(h5: Path, key_x: str, key_y: str, metric: str, target: Path) -> Path:
    """``metric`` (mean over the other swept keys) on the grid of ``key_x`` x ``key_y``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols, d = _read(h5, [key_x, key_y], metric)
    xs, ys = _values(d[key_x]), _values(d[key_y])
    Z = np.full((len(ys), len(xs)), np.nan)
    counts = np.zeros_like(Z)
    for x, y, v in zip(d[key_x].tolist(), d[key_y].tolist(), d[metric]):
        if np.isfinite(v):
            i, j = ys.index(y), xs.index(x)
            Z[i, j] = v if counts[i, j] == 0 else Z[i, j] + v
            counts[i, j] += 1
    Z = np.where(counts > 0, Z / np.maximum(counts, 1), np.nan)
    fig, ax = plt.subplots(figsize=(1.2 + 0.9 * max(len(xs), 4), 1.4 + 0.6 * max(len(ys), 3)))
    im = ax.imshow(Z, origin="lower", aspect="auto", cmap="viridis")
    ax.set_xticks(range(len(xs)), [f"{v:g}" if isinstance(v, float) else str(v) for v in xs])
    ax.set_yticks(range(len(ys)), [f"{v:g}" if isinstance(v, float) else str(v) for v in ys])
    ax.set_xlabel(key_label(key_x))
    ax.set_ylabel(key_label(key_y))
    fig.colorbar(im, ax=ax, label=metric_label(metric))
    finite = Z[np.isfinite(Z)]
    if len(xs) * len(ys) <= 80 and finite.size:
        mid = 0.5 * (finite.min() + finite.max())
        for i in range(len(ys)):
            for j in range(len(xs)):
                if np.isfinite(Z[i, j]):
                    ax.text(j, i, f"{Z[i, j]:.3g}", ha="center", va="center", fontsize=7,
                            color="black" if Z[i, j] > mid else "white")
                else:
                    ax.text(j, i, "failed", ha="center", va="center", fontsize=7, color="red")
    averaged = counts.max() > 1
    ax.set_title(f"{metric_label(metric)}" + ("\n(mean over the other swept keys)" if averaged else ""), fontsize=9)
    fig.tight_layout()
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
                ys.append(v.mean() if v.size else np.nan)
            pos = xs if numeric_x else list(range(len(xs)))
            ax.plot(pos, ys, marker="o", color=f"C{k}", label=LAW_NAMES.get(str(law), str(law)))
        if not numeric_x:
            ax.set_xticks(range(len(xs)), [str(v) for v in xs])
        ax.set_xlabel(key_label(key_x))
        ax.grid(True, alpha=0.3)
        if pv is not None:
            ax.set_title(f"{key_label(key_panel).split(' [')[0]} = {pv:g}" if isinstance(pv, float)
                         else f"{key_panel} = {pv}", fontsize=9)
    axes[0][0].set_ylabel(metric_label(metric))
    axes[0][-1].legend(title="motion law", fontsize=8)
    fig.suptitle(f"{metric_label(metric)} against {key_x}" + (" (mean over the other swept keys)" if averaged else ""),
                 fontsize=10)
    fig.tight_layout()
    return _save(fig, target)


def _save(fig, target: Path) -> Path:
    """Write the PNG under a temporary name, then rename (no partial figure)."""
    import os

    import matplotlib.pyplot as plt

    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(f".{target.name}.tmp-{os.getpid()}")
    try:
        fig.savefig(tmp, dpi=130, format="png")
        os.replace(tmp, target)
    finally:
        plt.close(fig)
        if tmp.exists():
            tmp.unlink()
    return target


def draw_sweep_figures(h5: Path, key_x: str, key_y: str, metric: str, out_dir: Path) -> list[Path]:
    """The heat map over (key_x, key_y) and the lines against key_x per law, as PNG in ``out_dir``."""
    safe = re.sub(r"[^A-Za-z0-9._-]+", "_", metric)
    return [heatmap(h5, key_x, key_y, metric, Path(out_dir) / f"heatmap_{safe}_{key_x}_{key_y}.png"),
            lines_per_law(h5, key_x, metric, Path(out_dir) / f"lines_{safe}_{key_x}.png", key_panel=key_y)]
