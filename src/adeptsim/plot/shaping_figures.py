"""Figures of the vibration-suppression chapter: the sensitivity curves of the input shapers
and the residual vibration, shaped against unshaped.  matplotlib is imported here only."""

from __future__ import annotations

from ..atomic import atomic_path

from pathlib import Path

import numpy as np

__all__ = ["draw_sensitivity", "draw_residuals"]


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, out: Path) -> Path:
    out = Path(out)
    try:
        with atomic_path(out, ".png") as tmp:
            fig.savefig(tmp, dpi=120, metadata={"Software": None}, bbox_inches="tight")
    finally:
        _plt().close(fig)
    return out


def draw_sensitivity(sens: dict, out: Path) -> Path:
    """Shaped residual at each f / f_design over the residual of the unshaped base law at the
    design frequencies (r = 1), one curve per shaper (log axis), with the closed form V(r) of
    one undamped mode (shaped / unshaped at the same r, ZV: |cos(pi r / 2)|) for its shape."""
    from ..profile import get_shaper, sensitivity

    from . import style as S

    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    r = np.asarray(sens["ratios"], dtype=float)
    rr = np.linspace(min(r.min(), 0.7), max(r.max(), 1.3), 241)
    values = [100 * np.asarray(v["relative_residual"]) for v in sens["shapers"].values()]
    floor = min(0.1 * min(float(np.min(y[y > 0])) for y in values if np.any(y > 0)), 1.0) if values else 1.0
    for k, (name, v) in enumerate(sens["shapers"].items()):
        ref = v.get("reference_residual_m")
        ax.plot(r, 100 * np.asarray(v["relative_residual"]), "o-", color=f"C{k}",
                label=f"{name}, elastic model" + (f" (reference {1e6 * ref:.3g} µm)" if ref is not None else ""))
        ax.plot(rr, np.maximum(100 * sensitivity(get_shaper(name), rr), floor), ":", color=f"C{k}", lw=1,
                label=f"{name}: V(r), one undamped mode (closed form)")
    ax.axhline(5, color="0.5", lw=0.8, ls="--", label="5 % (EI tolerance)")
    ax.axhline(100, color="0.3", lw=0.8, label="100 %: the unshaped base law at r = 1")
    ax.set_yscale("log")
    S.plain_log_ticks(ax)
    ax.set_xlabel("frequency ratio r = f / f_design [-]")
    ax.set_ylabel("shaped residual at r / unshaped at r = 1 [%]")
    top = max([100.0] + [float(np.max(y)) for y in values if y.size])
    ax.set_ylim(floor, 2.0 * top)
    ax.set_title(f"Shaper sensitivity, {sens['case']} (modes {sens['modes']}, {sens['space']} space)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2, loc="upper center", bbox_to_anchor=(0.5, -0.16))
    return _save(fig, out)


def draw_residuals(hist: dict, out: Path) -> Path:
    """``|X - X_static|`` after ``t_f`` of set 2's laws, unshaped against shaped (one panel per law)."""
    plt = _plt()
    laws = sorted({k.split("/")[1] for k in hist})
    fig, axes = plt.subplots(len(laws), 1, figsize=(6.4, 2.6 * len(laws)), squeeze=False)
    for ax, law in zip(axes[:, 0], laws):
        for key, h in hist.items():
            s, lw_, shaper = key.split("/")
            if lw_ != law:
                continue
            ax.plot(1e3 * np.asarray(h["t"]), 1e6 * np.asarray(h["deviation"]),
                    label="unshaped" if shaper == "none" else f"{shaper} shaper (modes 1, 2, task space)", lw=1)
        ax.set_yscale("log")
        ax.set_xlabel("time after t_f [ms]")
        ax.set_ylabel("|X - X_static| [um]")
        ax.set_title(f"{s}, {law}: residual vibration (undamped)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, out)
