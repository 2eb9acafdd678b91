"""Elastic coordinates of the superposed runs of a simulation set: bending of the proximal links
(thesis figures 4.5, 4.12) and tension-compression of the distal links (4.6, 4.13)."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np
from matplotlib.figure import Figure

from .. import style as S
from ..common import public
from . import runs as R

#: Elastic coordinates: (block name, link, columns of sim/q_e) for 3 modes per link.
_BLOCKS = {"bending": (("q_{e11}", "left proximal link", 0), ("q_{e21}", "right proximal link", 6)),
           "axial": (("q_{e12}", "left distal link", 3), ("q_{e22}", "right distal link", 9))}
_KIND_TEXT = {"bending": "bending of the proximal links", "axial": "tension-compression of the distal links"}


# ------------------------------------------------------------- elastic coordinates (4.5, 4.6, 4.12, 4.13)
_ELASTIC_FIG = {("bending", 1): "4.5", ("axial", 1): "4.6", ("bending", 2): "4.12", ("axial", 2): "4.13"}


@S.styled
def _draw_elastic(sim_artifacts, *, kind: str = "both", modes: Sequence[int] = (0,), figure: str | None = None,
                  title: str | None = None) -> Figure:
    if kind not in ("bending", "axial", "both"):
        raise ValueError(f"kind = {kind!r}; expected 'bending', 'axial' or 'both'")
    arts, cases, paths, laws = R.load_runs(sim_artifacts)
    kinds = ["bending", "axial"] if kind == "both" else [kind]
    if figure is None and kind != "both":
        figure = _ELASTIC_FIG.get((kind, R.set_of(cases)))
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
            s, unit = S.length_unit(top)
            for a, c, q in zip(arts, cases, qb):
                for m in modes:
                    ax.plot(a["sim/t"], q[:, m] * s, **R.run_style(c, paths, laws, alpha=alphas[m], zorder=3))
            R.mark_tf(ax, arts)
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
        R.xlim_t(ax, arts)
    what = " and ".join(_KIND_TEXT[k] for k in kinds)
    R.legend_below(fig, R.key_columns(cases, R.tf_extras()))
    S.suptitle(fig, title or S.thesis_title(f"Elastic coordinates: {what}, {R.conditions(cases)}", figure))
    return fig


@public(_draw_elastic, 1)
def fig_sim_elastic(sim_artifacts, out, *, kind: str = "both", modes: Sequence[int] = (0,),
                    figure: str | None = None, title: str | None = None) -> Path:
    """Elastic coordinates [µm] against time [s]: ``kind='bending'`` q_e11, q_e21 (proximal
    links, thesis figures 4.5 set 1 and 4.12 set 2), ``'axial'`` q_e12, q_e22 (distal links,
    4.6 and 4.13) or ``'both'`` (2 x 2 panels).  ``modes``: which of the 3 modes per link
    (default the first, which carries > 95 % of the amplitude; the panel titles give the
    peak of the others relative to it)."""
