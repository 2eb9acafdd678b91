"""One figure of one artefact: what a single run of a stage computed (``adeptsim plot``).

:func:`draw_artifact` dispatches on the artefact's stage and returns a
:class:`~matplotlib.figure.Figure`; :func:`plot_artifact` writes it to PNG.  The thesis-figure
functions of :mod:`.path_figures` and :mod:`.modal_figures` are reused where they already draw
a stage's result (the blended cycle, the frequency maps, the frequencies along the cycle); the
other stages get a figure here.  Every panel has axes with units; times are seconds, lengths mm
or µm as they read best.

The figures of the dynamic stages (simulate, shape, fecheck) live in
:mod:`.artifact_dynamics_figures`.  A stage added later registers its own figure with
:func:`figure_for` (``@figure_for("name")``).
"""

from __future__ import annotations

from ..atomic import atomic_path

from pathlib import Path
from typing import Callable

import numpy as np
from matplotlib.figure import Figure

from ..artifacts import Artifact, read_artifact
from ..errors import ArtifactError
from . import style as S
from .common import save
from .modal_figures import draw_map, fig_frequencies_along, robot_marks
from .path_figures import fig_blends

DrawFn = Callable[[Artifact], Figure]
#: stage name -> function drawing one artefact of that stage.
ARTIFACT_FIGURES: dict[str, DrawFn] = {}

_SIDES = ("left", "right")


def figure_for(stage: str) -> Callable[[DrawFn], DrawFn]:
    """Register ``draw(artifact) -> Figure`` as the figure of ``stage``'s artefacts."""

    def deco(fn: DrawFn) -> DrawFn:
        ARTIFACT_FIGURES[stage] = S.styled(fn)
        return fn

    return deco


def _describe(art: Artifact) -> str:
    c = S.case_of(art)
    parts = [f"case {c.get('name', '?')}"]
    if "path" in c:
        parts.append(S.blend_label(c))
    if "profile" in c and art.stage != "path":
        # a law that sets its own duration (time_optimal, elastic_optimal, ...) reports it in the
        # profile and simulate JSON; an artefact without it (fecheck) does not quote the case's
        t_f = art.json.get("cycle_time_s")
        prof = c["profile"]
        own = prof["law"] in ("time_optimal", "jerk_limited") or (
            prof["law"] == "elastic_optimal" and prof.get("objective") in (None, "time"))
        if t_f is None and not own:
            t_f = prof["cycle_time"]
        parts.append(f"{S.law_label(c)}, $t_f$ = {float(t_f):.4g} s" if t_f is not None
                     else f"{S.law_label(c)}, $t_f$ set by the law")
    return ", ".join(parts)


def _length_unit(values) -> tuple[float, str]:
    """Scale and unit for lengths [m]: µm below 2 mm, else mm."""
    big = float(np.nanmax(np.abs(values))) if np.size(values) else 0.0
    return (1e6, "µm") if big < 2e-3 else (1e3, "mm")


def _mark_tf(ax, tf: float, t_end: float, label: bool = True) -> None:
    ax.axvline(tf, **S.TF_LINE, label="$t_f$ (end of the motion)" if label else None)
    if t_end > tf:
        ax.axvspan(tf, t_end, **S.HOLD_SPAN_ONE_RUN, label="hold at the place point" if label else None)


# ----------------------------------------------------------------------------- path
@figure_for("path")
def _draw_path(art: Artifact) -> Figure:
    return fig_blends.draw([art], title=f"Blended Adept cycle: {_describe(art)}")


# ----------------------------------------------------------------------------- profile
_DESIGNED_ON = {"rigid": "designed on the rigid model", "elastic": "designed on the elastic model"}


@figure_for("profile")
def _draw_profile(art: Artifact) -> Figure:
    if "design/s" in art.datasets:
        return _draw_optimal_design(art)
    t = art["trajectory/t"]
    sig, V, A = art["trajectory/sigma"], art["trajectory/velocity"], art["trajectory/acceleration"]
    speed, acc = art["trajectory/speed"], art["trajectory/accel_norm"]
    fig = Figure(figsize=(8.5, 8.0), layout="constrained")
    ax_s, ax_v, ax_a = fig.subplots(3, 1, sharex=True)
    ax_s.plot(t, sig * 1e3, color="C0")
    ax_s.set_ylabel("arc length s [mm]")
    ax_s.set_title(f"(a) position along the path (length {sig[-1] * 1e3:.4g} mm)", loc="left")
    for ax, X, norm, name, unit in ((ax_v, V, speed, "X'", "m/s"), (ax_a, A, acc, "X''", "m/s²")):
        ax.plot(t, X[:, 0], color="C1", lw=1.0, label=f"{name}$_x$")
        ax.plot(t, X[:, 1], color="C2", lw=1.0, label=f"{name}$_y$")
        ax.plot(t, norm, color="k", lw=1.4, label=f"‖{name}‖")
        ax.axhline(0.0, color="0.4", lw=0.6)
        ax.set_ylabel(f"{name} [{unit}]")
        ax.legend(loc="upper right", ncols=3)
    ts, ta = float(art.summary["t_max_speed"]), float(art.summary["t_max_accel"])
    vmax, amax = float(art.summary["max_speed"]), float(art.summary["max_accel"])
    ax_v.plot([ts], [vmax], "o", color="k", ms=4)
    ax_a.plot([ta], [amax], "o", color="k", ms=4)
    ax_v.set_title(f"(b) velocity; ● peak speed {vmax:.4g} m/s at t = {ts:.4g} s", loc="left")
    ax_a.set_title(f"(c) acceleration; ● peak {amax:.4g} m/s² at t = {ta:.4g} s", loc="left")
    ax_a.set_xlabel("time t [s]")
    ax_a.set_xlim(float(t[0]), float(t[-1]))
    designed = _DESIGNED_ON.get(str(art.attrs.get("design_model", "")))
    S.suptitle(fig, f"Task-space trajectory: {_describe(art)}" + (f"\n({designed})" if designed else ""))
    return fig


def _draw_optimal_design(art: Artifact) -> Figure:
    """A law solved on the elastic model: its path speed against TOPP-RA's rigid time-optimal
    profile, the torques its design model predicts (elastic and rigid) against the motor limits,
    and the path acceleration and jerk (the control)."""
    js = art.json
    L_path = float(js["total_length_m"])
    s, sd, t = art["design/s"], art["design/s_dot"], art["design/t"]
    fig = Figure(figsize=(11.0, 9.0), layout="constrained")
    ax_v, ax_tq, ax_a = fig.subplots(3, 1)
    ax_v.plot(art["design/rigid_limit_s"] * L_path * 1e3, art["design/rigid_limit_s_dot"] * L_path, color="0.45",
              lw=1.2, ls="--", label=f"rigid time-optimal (TOPP-RA), $t_f$ = {float(js['rigid_bound_s']):.4g} s")
    ax_v.plot(s * L_path * 1e3, sd * L_path, color="C0", lw=1.6,
              label=f"elastic-optimal, $t_f$ = {float(js['cycle_time_s']):.4g} s")
    ax_v.set_xlabel("arc length s [mm]")
    ax_v.set_ylabel("path speed ds/dt [m/s]")
    ax_v.set_xlim(0.0, L_path * 1e3)
    ax_v.set_ylim(bottom=0.0)
    ax_v.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    ax_v.set_title("(a) path speed along the path, against the rigid limit", loc="left")
    tq, rig, lim = art["design/torque"], art["design/rigid_torque"], art["design/max_torque"]
    for k, side in enumerate(_SIDES):
        c = ("C0", "C3")[k]
        if "design/verified_torque" in art.datasets:
            ax_tq.plot(art["design/verified_t"], art["design/verified_torque"][:, k], color=c, lw=1.4,
                       label=f"{side}, elastic (full simulation)")
        ax_tq.plot(t, tq[:, k], color=c, lw=0.0, marker=".", ms=3, label=f"{side}, elastic (design model, nodes)")
        ax_tq.plot(t, rig[:, k], color=c, lw=0.9, ls=":", label=f"{side}, rigid")
    for k, v in enumerate(lim):
        for sign in (1, -1):
            ax_tq.axhline(sign * v, color="k", lw=0.8, ls=(0, (6, 3)),
                          label="motor limits" if (k, sign) == (0, 1) else None)
    full = js.get("verified_max_torque_nm")
    ax_tq.set_title("(b) actuator torques; full elastic simulation peaks "
                    + (f"{full[0]:.4g}, {full[1]:.4g} N m" if full else "not computed"), loc="left")
    ax_tq.set_xlabel("time t [s]")
    ax_tq.set_ylabel("torque [N m]")
    ax_tq.set_xlim(float(t[0]), float(t[-1]))
    ax_tq.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    acc = art["design/s_ddot"] * L_path
    jerk = art["design/jerk"] * L_path
    ax_a.plot(t, acc, color="C2", lw=1.4, label="path acceleration")
    ax_a.set_ylabel("d²s/dt² [m/s²]")
    ax_a.set_xlabel("time t [s]")
    ax_j = ax_a.twinx()
    ax_j.stairs(jerk / 1e3, t, color="C1", lw=0.8, label="path jerk (the control)")
    ax_j.set_ylabel("d³s/dt³ [km/s³]")
    ax_a.set_xlim(float(t[0]), float(t[-1]))
    h1, l1 = ax_a.get_legend_handles_labels()
    h2, l2 = ax_j.get_legend_handles_labels()
    ax_a.legend(h1 + h2, l1 + l2, loc="upper left", bbox_to_anchor=(1.08, 1.0), fontsize="small")
    ax_a.set_title("(c) path acceleration and jerk", loc="left")
    S.suptitle(fig, f"Elastic-optimal law ({js.get('objective', 'time')}): {_describe(art)}")
    return fig


# ----------------------------------------------------------------------------- ik
_JOINTS = (("q_{11}", 0, "C0", "-"), ("q_{12}", 1, "C0", ":"), ("q_{21}", 2, "C3", "-"), ("q_{22}", 3, "C3", ":"))


@figure_for("ik")
def _draw_ik(art: Artifact) -> Figure:
    t = art["joints/t"]
    fig = Figure(figsize=(8.5, 8.4), layout="constrained")
    axs = fig.subplots(3, 1, sharex=True)
    names = (("q", "joint angle", "rad"), ("qd", "joint rate", "rad/s"), ("qdd", "joint acceleration", "rad/s²"))
    for ax, (key, what, unit), letter in zip(axs, names, "abc"):
        Q = art[f"joints/{key}"]
        for sym, col, colour, ls in _JOINTS:
            dots = {"q": "", "qd": r"\dot", "qdd": r"\ddot"}[key]
            label = f"${dots}{{{sym}}}$" + (" (actuated)" if ls == "-" else " (passive)")
            ax.plot(t, Q[:, col], color=colour, ls=ls, lw=1.2 if ls == "-" else 1.0, label=label)
        ax.set_ylabel(f"{what} [{unit}]")
        ax.set_title(f"({letter}) {what}s: left leg blue, right leg red; actuated solid, passive dotted",
                     loc="left")
    axs[0].legend(loc="best", ncols=2, fontsize=7.5)
    axs[-1].set_xlabel("time t [s]")
    axs[-1].set_xlim(float(t[0]), float(t[-1]))
    j = art.json
    rates = ", ".join(f"{v:.4g}" for v in j.get("max_joint_rate_rad_s", []))
    S.suptitle(fig, f"Rigid inverse kinematics: {_describe(art)}; peak actuated rates {rates} rad/s, "
                   f"min transmission {float(j.get('min_transmission', np.nan)):.3g}")
    return fig


# ----------------------------------------------------------------------------- workspace
@figure_for("workspace")
def _draw_workspace(art: Artifact) -> Figure:
    x, y = art["workspace/x"], art["workspace/y"]
    R = np.asarray(art["workspace/reachable"], dtype=bool)
    fig = Figure(figsize=(12.0, 4.6), layout="constrained")
    axs = fig.subplots(1, 3, sharex=True, sharey=True)
    for ax, key, what in zip(axs, ("transmission", "serial", "parallel"),
                             ("transmission index", "serial conditioning", "parallel conditioning")):
        F = np.where(R, np.asarray(art[f"workspace/{key}"], dtype=float), np.nan)
        cs = ax.pcolormesh(x, y, F, shading="nearest", vmin=0.0, vmax=1.0)
        robot_marks(ax, S.case_of(art), legend=ax is axs[0])
        ax.set_aspect("equal")
        ax.grid(False)
        ax.set_xlabel("x [m]")
        ax.set_title(f"{what} [–]")
    axs[0].set_ylabel("y [m]")
    axs[0].legend(loc="lower left", fontsize=7)
    cb = fig.colorbar(cs, ax=axs, shrink=0.85, aspect=30)
    cb.set_label("index [–] (0: singular, 1: best); white: out of reach")
    S.suptitle(fig, f"Workspace map ({int(R.sum())} of {R.size} grid points reachable): case "
                   f"{S.case_of(art).get('name', '?')}")
    return fig


# ----------------------------------------------------------------------------- modal
@figure_for("modal")
def _draw_modal(art: Artifact) -> Figure:
    if "grid/frequencies" in art.datasets:
        return _draw_modal_grid(art)
    if "along/frequencies" in art.datasets:
        return fig_frequencies_along.draw([art], title=f"First natural frequencies along the cycle: "
                                                       f"{_describe(art)}")
    return _draw_modal_points(art)


def _draw_modal_grid(art: Artifact) -> Figure:
    nk = art["grid/frequencies"].shape[-1]
    fig = Figure(figsize=(4.6 * nk, 4.4), layout="constrained")
    axs = np.atleast_1d(fig.subplots(1, nk))
    for k, ax in enumerate(axs):
        draw_map(fig, ax, art, k, colorbar="horizontal", legend=k == 0)
        ax.set_title(f"$f_{k + 1}$")
    axs[0].legend(loc="lower left", fontsize=7)
    m = float(art.summary["payload"])
    S.suptitle(fig, f"Natural frequencies over the workspace, tool mass {m:g} kg: case "
                   f"{S.case_of(art).get('name', '?')} (white: out of reach or within the singularity margin)")
    return fig


def _draw_modal_points(art: Artifact) -> Figure:
    P, F = art["points/position"], art["points/frequencies"]
    deflection = art.datasets.get("points/deflection")
    n, nk = F.shape
    ncols = 2 if deflection is not None else 1
    fig = Figure(figsize=(5.0 + 2.6 * ncols + 0.5 * n, 4.4), layout="constrained")
    axs = np.atleast_1d(fig.subplots(1, ncols))
    width = 0.8 / nk
    xs = np.arange(n)
    labels = [f"({p[0]:.3g}, {p[1]:.3g}) m" for p in P]
    ax = axs[0]
    for k in range(nk):
        bars = ax.bar(xs + (k - (nk - 1) / 2) * width, F[:, k], width, label=f"$f_{k + 1}$", color=f"C{k}")
        ax.bar_label(bars, fmt="%.4g", fontsize=7, padding=1)
    ax.set_yscale("log")
    S.plain_log_ticks(ax)
    ax.set_xticks(xs, labels)
    ax.set_xlabel("end-effector point")
    ax.set_ylabel("natural frequency [Hz] (log scale)")
    ax.set_title("(a) lowest natural frequencies", loc="left")
    ax.legend(loc="upper left")
    ax.margins(y=0.15)
    if deflection is not None:
        D = np.asarray(deflection, dtype=float)
        scale, unit = _length_unit(D)
        load = art.datasets.get("points/load")
        axd = axs[1]
        for j, name in enumerate(("x", "y")):
            bars = axd.bar(xs + (j - 0.5) * 0.35, D[:, j] * scale, 0.35, label=f"δ$_{name}$", color=f"C{j + 4}")
            big = float(np.max(np.abs(D))) * scale
            axd.bar_label(bars, labels=[f"{v:.3g}" if abs(v) > 1e-3 * big else "0" for v in D[:, j] * scale],
                          fontsize=7, padding=1)
        axd.axhline(0.0, color="0.4", lw=0.6)
        axd.set_xticks(xs, labels)
        axd.set_xlabel("end-effector point")
        axd.set_ylabel(f"static deflection [{unit}]")
        ftxt = f" under F = ({load[0]:g}, {load[1]:g}) N" if load is not None else ""
        axd.set_title(f"(b) end-effector deflection{ftxt}", loc="left")
        axd.legend(loc="best")
    S.suptitle(fig, f"Natural frequencies at {n} point{'s' if n != 1 else ''}, tool mass "
                   f"{float(art.summary['payload']):g} kg: case {S.case_of(art).get('name', '?')}")
    return fig


# ----------------------------------------------------------------------------- entry points
def draw_artifact(artifact: Artifact | str | Path) -> Figure:
    """The figure of one artefact (its stage picks the drawing)."""
    art = artifact if isinstance(artifact, Artifact) else read_artifact(Path(artifact))
    try:
        draw = ARTIFACT_FIGURES[art.stage]
    except KeyError:
        raise ArtifactError(f"{art.path}: no figure for '{art.stage}' artefacts; `adeptsim plot` draws "
                            f"{', '.join(sorted(ARTIFACT_FIGURES))} artefacts") from None
    return draw(art)


def plot_artifact(artifact: Artifact | str | Path, out: str | Path) -> Path:
    """Draw one artefact and write the PNG to ``out`` atomically (temporary file + rename, so
    a failure leaves no partial figure); returns ``out``."""
    fig = draw_artifact(artifact)
    out = Path(out)
    with atomic_path(out, ".png") as tmp:
        save(fig, tmp)
    return out


from . import artifact_dynamics_figures  # noqa: E402,F401  (registers simulate, shape, fecheck)
from . import control_figures  # noqa: E402,F401  (registers track, loop)
