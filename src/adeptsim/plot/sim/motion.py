"""End-effector motion of the superposed runs of a simulation set: task-space speed and
acceleration, actual over desired (thesis figures 4.3, 4.10, 4.17), and the path and position
error near the place point (4.16)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from .. import style as S
from ..common import public
from . import runs as R

# ----------------------------------------------------------------------------- task space (4.3, 4.10, 4.17)
_TASK_FIG = {1: "4.3", 2: "4.10", 3: "4.17"}


@S.styled
def _draw_task_space(sim_artifacts, *, figure: str | None = None, title: str | None = None) -> Figure:
    arts, cases, paths, laws = R.load_runs(sim_artifacts)
    figure = R.auto_figure(cases, _TASK_FIG) if figure is None else figure
    fig = Figure(figsize=(9.0, 7.6), layout="constrained")
    ax_v, ax_a = fig.subplots(2, 1, sharex=True)
    for a in arts:
        t = a["sim/t"]
        ax_v.plot(t, np.linalg.norm(a["sim/V_desired"], axis=1), **S.DESIRED)
        ax_a.plot(t, np.linalg.norm(a["sim/A_desired"], axis=1), **S.DESIRED)
    amax = []
    for a, c in zip(arts, cases):
        st = R.run_style(c, paths, laws, zorder=3)
        t = a["sim/t"]
        ax_v.plot(t, np.linalg.norm(a["sim/V_actual"], axis=1), **st)
        acc = np.linalg.norm(a["sim/A_actual"], axis=1)
        ax_a.plot(t, acc, **st)
        amax.append(float(acc.max()))
    for ax in (ax_v, ax_a):
        R.mark_tf(ax, arts)
    ax_v.set_ylabel("speed ‖Ẋ‖ [m/s]")
    ax_a.set_ylabel("acceleration ‖Ẍ‖ [m/s²]")
    ax_a.set_xlabel("time t [s]")
    ax_v.set_ylim(bottom=0.0)
    ax_a.set_ylim(0.0, 1.05 * max(amax))
    R.xlim_t(ax_a, arts)
    ax_v.set_title("(a) end-effector speed: actual (elastic model, coloured) and desired (grey)")
    ax_a.set_title(f"(b) acceleration norm: actual and desired; peaks of the actual motion "
                   f"{min(amax):.4g}–{max(amax):.4g} m/s²")
    R.legend_below(fig, R.key_columns(cases, [R.desired_extra(), *R.tf_extras()]))
    S.suptitle(fig, title or S.thesis_title(
        f"Task-space speed and acceleration with elastic deformation, {R.conditions(cases)}", figure))
    return fig


@public(_draw_task_space, 1)
def fig_sim_task_space(sim_artifacts, out, *, figure: str | None = None, title: str | None = None) -> Path:
    """Speed ‖Ẋ‖ [m/s] and acceleration norm ‖Ẍ‖ [m/s²] against time [s] of the actual (elastic)
    end-effector motion, over the desired motion in grey, with t_f and the hold window
    marked (thesis figures 4.3 set 1, 4.10 set 2, 4.17 set 3; chosen from payload and t_f)."""


# ----------------------------------------------------------------------------- position (4.16)
_POSITION_FIG = {3: "4.16"}


@S.styled
def _draw_position(sim_artifacts, *, window: float | None = None, figure: str | None = None,
                   title: str | None = None) -> Figure:
    arts, cases, paths, laws = R.load_runs(sim_artifacts)
    figure = R.auto_figure(cases, _POSITION_FIG) if figure is None else figure
    fig = Figure(figsize=(10.0, 7.4), layout="constrained")
    gs = fig.add_gridspec(2, 2, width_ratios=[1.0, 1.5])
    ax_p = fig.add_subplot(gs[:, 0])
    ax_x = fig.add_subplot(gs[0, 1])
    ax_y = fig.add_subplot(gs[1, 1], sharex=ax_x)
    emax = max(float(np.max(np.abs(a["sim/position_error"]))) for a in arts)
    s, unit = S.length_unit(emax)
    lift = max(float(c["path"]["lift"]) for c in cases)
    win = float(window) if window is not None else 1.2 * lift
    for a in arts:  # desired path near the place point [mm]
        i_f = int(a.attrs["i_f"])
        Xp = a["sim/X_desired"][i_f]
        Xd = a["sim/X_desired"] - Xp
        near = np.linalg.norm(Xd, axis=1) <= win
        ax_p.plot(Xd[near, 0] * 1e3, Xd[near, 1] * 1e3, **S.DESIRED)
    xs = []
    for a, c in zip(arts, cases):
        st = R.run_style(c, paths, laws, zorder=3)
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
        R.mark_tf(ax, arts)
        ax.axhline(0.0, color="0.4", lw=0.6)
    ax_x.set_ylabel(f"e$_x$ = x$_{{actual}}$ − x$_{{desired}}$ [{unit}]")
    ax_y.set_ylabel(f"e$_y$ = y$_{{actual}}$ − y$_{{desired}}$ [{unit}]")
    ax_y.set_xlabel("time t [s]")
    ax_x.tick_params(labelbottom=False)
    R.xlim_t(ax_y, arts)
    ax_x.set_title("(b) position error along x (includes the static sag under gravity and payload)")
    ax_y.set_title("(c) position error along y")
    R.legend_below(fig, R.key_columns(cases, [R.desired_extra(), *R.tf_extras()]))
    S.suptitle(fig, title or S.thesis_title(f"Task-space position near the place point, {R.conditions(cases)}", figure))
    return fig


@public(_draw_position, 1)
def fig_sim_position(sim_artifacts, out, *, window: float | None = None, figure: str | None = None,
                     title: str | None = None) -> Path:
    """(a) End-effector path, actual over desired (grey), within ``window`` [m] (default 1.2 x
    the lift) of the place point [mm]; (b, c) position error components x, y against time
    [µm, or mm when they exceed 2 mm] (thesis figure 4.16, set 3)."""
