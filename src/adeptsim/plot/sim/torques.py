"""Actuator torques of the superposed runs of a simulation set (thesis figures 4.4, 4.11)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from .. import style as S
from ..common import public
from . import runs as R

# ----------------------------------------------------------------------------- torques (4.4, 4.11)
_TORQUE_FIG = {1: "4.4", 2: "4.11"}
_SIDE = ("left", "right")
_ACT = ("11", "21")


@S.styled
def _draw_torques(sim_artifacts, *, figure: str | None = None, title: str | None = None) -> Figure:
    arts, cases, paths, laws = R.load_runs(sim_artifacts)
    figure = R.auto_figure(cases, _TORQUE_FIG) if figure is None else figure
    fig = Figure(figsize=(9.0, 7.6), layout="constrained")
    axs = fig.subplots(2, 1, sharex=True, sharey=True)
    peaks = np.array([np.max(np.abs(a["sim/tau"]), axis=0) for a in arts])
    for a, c in zip(arts, cases):
        st = R.run_style(c, paths, laws, zorder=3)
        for j, ax in enumerate(axs):
            ax.plot(a["sim/t"], a["sim/tau"][:, j], **st)
    jumps = False
    for j, ax in enumerate(axs):
        R.mark_tf(ax, arts)
        jumps = R.mark_jumps(ax, arts, cases, laws) or jumps
        ax.axhline(0.0, color="0.4", lw=0.6)
        ax.set_ylabel(rf"$\tau_{{{_ACT[j]}}}$ [N m]")
        ax.set_title(f"({'ab'[j]}) {_SIDE[j]} actuator q{_ACT[j]}: peak |τ| {peaks[:, j].min():.4g}–"
                     f"{peaks[:, j].max():.4g} N m over the runs", loc="left")
    axs[-1].set_xlabel("time t [s]")
    R.xlim_t(axs[-1], arts)
    extras = [*R.tf_extras()] + ([R.jump_extra()] if jumps else [])
    R.legend_below(fig, R.key_columns(cases, extras))
    S.suptitle(fig, title or S.thesis_title(
        f"Actuator torques (inverse dynamic model, eq. 2.50), {R.conditions(cases)}", figure))
    return fig


@public(_draw_torques, 1)
def fig_sim_torques(sim_artifacts, out, *, figure: str | None = None, title: str | None = None) -> Path:
    """Torques τ11, τ21 [N m] of the left and right actuators against time [s], with t_f, the
    hold window and the jumps of the desired acceleration (▼, law colour) marked (thesis
    figures 4.4 set 1, 4.11 set 2)."""
