"""Spectral content of the elastic coordinates of the superposed runs of a simulation set
(thesis figures 4.7, 4.14), with the natural-frequency bands along the cycle shaded."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from .. import style as S
from ..common import load_all, public
from . import runs as R

# ----------------------------------------------------------------------------- spectra (4.7, 4.14)
_SPECTRA_FIG = {1: "4.7", 2: "4.14"}


def modal_bands(modal_artifacts, fmax: float) -> list[tuple[int, float, float]]:
    """(mode, min, max) [Hz] of the natural frequencies along the cycle from ``modal --along``
    artefacts (JSON ``along_band_hz``, or the ``along/frequencies`` dataset), below ``fmax``."""
    if modal_artifacts is None:
        return []
    arts = load_all(modal_artifacts, "modal")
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




def spectrum(ax, arts, cases, paths, laws, fmax, *, peaks: int, colour_by_path: bool = False) -> list[np.ndarray]:
    vals = []
    for a, c in zip(arts, cases):
        st = R.run_style(c, paths, laws, zorder=3)
        if colour_by_path:
            st["color"] = f"C{paths[R.path_key(c)]['order'] % 10}"
        f, P = a["spectrum/f"], a["spectrum/psd_q_e"] * 1e12  # m²/Hz -> µm²/Hz
        m = (f <= fmax) & (P > 0)
        ax.semilogy(f[m], P[m], **st)
        vals.append(P[m])
        # psd_peaks_hz is in ascending frequency: mark the ``peaks`` highest of those below fmax
        bins = [int(np.argmin(np.abs(f - float(fp)))) for fp in a.json.get("psd_peaks_hz", []) or []
                if float(fp) <= fmax]
        for k in sorted(bins, key=lambda k: -P[k])[:peaks]:
            ax.plot([f[k]], [P[k]], ls="none", marker="o", ms=3.2, mfc="none", mec=st["color"], mew=0.8, zorder=5)
    return vals


@S.styled
def _draw_spectra(sim_artifacts, *, modal=None, mark_hz: Sequence[float] | None = None, fmax: float = 700.0,
                  peaks: int = 2, figure: str | None = None, title: str | None = None) -> Figure:
    arts, cases, paths, laws = R.load_runs(sim_artifacts)
    figure = R.auto_figure(cases, _SPECTRA_FIG) if figure is None else figure
    fig = Figure(figsize=(9.0, 6.4), layout="constrained")
    ax = fig.add_subplot()
    vals = spectrum(ax, arts, cases, paths, laws, fmax, peaks=peaks)
    extras: list[tuple[Any, str]] = []
    for k, x0, x1 in modal_bands(modal, fmax):
        colr = S.BAND_COLOURS[k % len(S.BAND_COLOURS)]
        ax.axvspan(x0, x1, color=colr, alpha=0.25, lw=0, zorder=0)
        extras.append((Patch(color=colr, alpha=0.35, lw=0), f"$f_{k + 1}$ along the cycle: {x0:.4g}–{x1:.4g} Hz"))
    for n, fk in enumerate(mark_hz or ()):
        ax.axvline(float(fk), color="0.3", ls=(0, (1, 2)), lw=1.0, zorder=2)
        if n == 0:
            extras.append((Line2D([], [], color="0.3", ls=(0, (1, 2)), lw=1.0), "natural frequencies (given)"))
    if peaks > 0:
        extras.append((Line2D([], [], ls="none", marker="o", ms=3.5, mfc="none", mec="0.3", mew=0.8),
                       f"resonance peaks of each run (JSON psd_peaks_hz, the {peaks} highest)"))
    S.log_floor(ax, vals, decades=7.0)
    ax.set_xlim(0.0, fmax)
    ax.set_xlabel("frequency f [Hz]")
    ax.set_ylabel("PSD of q$_e$, summed over the elastic coordinates [µm²/Hz]")
    df = float(np.median(np.diff(arts[0]["spectrum/f"])))
    ax.set_title(f"Welch PSD ({df:g} Hz resolution) over the cycle and the hold window; 0–{fmax:g} Hz")
    R.legend_below(fig, R.key_columns(cases, extras))
    S.suptitle(fig, title or S.thesis_title(
        f"Spectral content of the elastic coordinates, {R.conditions(cases)}", figure))
    return fig


@public(_draw_spectra, 1)
def fig_sim_spectra(sim_artifacts, out, *, modal=None, mark_hz: Sequence[float] | None = None, fmax: float = 700.0,
                    peaks: int = 2, figure: str | None = None, title: str | None = None) -> Path:
    """PSD of q_e summed over the coordinates [µm²/Hz, log] from 0 to ``fmax`` [Hz] (thesis
    figures 4.7 set 1, 4.14 set 2).  ``modal``: ``modal --along`` artefacts whose f1, f2 bands
    along the cycle are shaded; ``mark_hz``: frequencies drawn as dotted lines; ``peaks``: how
    many of each run's ``psd_peaks_hz`` (JSON) to mark with ○."""
