"""Figures of the vibration-suppression chapter: the sensitivity curves of the input
shapers and the residual vibration, shaped against unshaped.  matplotlib is imported here only."""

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
    """Residual ratio (shaped / base law alone) against f / f_design, one curve per shaper, with
    the closed form of one undamped mode for ZV (|cos(pi r / 2)|) as reference."""
    from ..profile import get_shaper, sensitivity

    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    r = np.asarray(sens["ratios"], dtype=float)
    rr = np.linspace(min(r.min(), 0.7), max(r.max(), 1.3), 241)
    for k, (name, v) in enumerate(sens["shapers"].items()):
        ax.plot(r, 100 * np.asarray(v["residual_ratio"]), "o-", color=f"C{k}", label=f"{name}, elastic model")
        ax.plot(rr, 100 * sensitivity(get_shaper(name), rr), ":", color=f"C{k}", lw=1,
                label=f"{name}, one undamped mode (closed form)")
    ax.axhline(5, color="0.5", lw=0.8, ls="--", label="5 % (EI tolerance)")
    ax.set_xlabel("frequency ratio r = f / f_design [-]")
    ax.set_ylabel("residual vibration, shaped / unshaped [%]")
    ax.set_ylim(0, max(60.0, 100 * max(max(v["residual_ratio"]) for v in sens["shapers"].values()) * 1.05))
    ax.set_title(f"Shaper sensitivity, {sens['case']} (modes {sens['modes']}, {sens['space']} space)")
    ax.grid(True, alpha=0.3)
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
