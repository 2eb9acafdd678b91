"""Figures of an ``optimize`` study: the Pareto front of total time against peak torque with
the thesis's twelve trajectories of the same case, the optimisation history, and the residual
vibration of the best design with and without its input shaper.

Plotting only: the numbers come from the study (:mod:`adeptsim.study.optimize_results`); the
residual figure reads the ``simulate`` artefacts of the designs it shows, which the study
writes (:func:`adeptsim.study.optimize_run.residual_designs`).
"""

from __future__ import annotations

from ..atomic import atomic_path

import math
from pathlib import Path

import numpy as np

DPI = 120
_LAW_MARKERS = {"poly7": "o", "bangbang": "s", "trapezoid 1/4": "^", "trapezoid 1/8": "v"}
_PATH_COLOURS = {"lame": "C0", "clothoid": "C1", "polar": "C2"}


def _figure(w: float = 7.0, h: float = 4.6):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _save(fig, out: Path) -> Path:
    out = Path(out)
    with atomic_path(out, out.suffix) as tmp:
        fig.savefig(tmp, dpi=DPI, metadata={"Software": None})
    return out


def draw_pareto(case, res, refs):
    """Total time against peak torque: every simulated trial, the feasible front, the thesis's
    twelve trajectories of the case and the torque limit."""
    from ..study.optimize_results import front

    fig = _figure(7.5, 5.6)
    ax = fig.add_subplot()
    done = [r for r in res.rows if r.state == "COMPLETE" and r.metrics]
    feas = [r for r in done if r.feasible]
    infeas = [r for r in done if not r.feasible]
    if infeas:
        ax.scatter([r.metrics["total_time"] for r in infeas], [r.metrics["max_torque"] for r in infeas],
                   s=9, marker="x", color="0.75", lw=0.8, label=f"infeasible trials ({len(infeas)})")
    if feas:
        ax.scatter([r.metrics["total_time"] for r in feas], [r.metrics["max_torque"] for r in feas],
                   s=10, color="0.45", label=f"feasible trials ({len(feas)})")
        pts = [[r.metrics["total_time"], r.metrics["max_torque"]] for r in feas]
        idx = sorted(front(pts), key=lambda i: pts[i])
        fx, fy = [pts[i][0] for i in idx], [pts[i][1] for i in idx]
        ax.step(fx, fy, where="post", color="k", lw=1.4, label=f"Pareto front ({len(idx)} designs)")
        ax.plot(fx, fy, "o", color="k", ms=4)
    if res.best is not None:
        ax.plot(res.best.metrics["total_time"], res.best.metrics["max_torque"], "*", color="gold", mec="k",
                ms=15, zorder=5, label=f"best {res.objectives[0]} (trial {res.best.number})")
    for ref in refs:
        if not (math.isfinite(ref["total_time"]) and math.isfinite(ref["max_torque"])):
            continue
        path, law = ref["label"].split(" ", 1)
        ax.plot(ref["total_time"], ref["max_torque"], _LAW_MARKERS.get(law, "D"), mfc="none",
                mec=_PATH_COLOURS.get(path, "C3"), mew=1.6, ms=8, zorder=4)
    lim = case.optimize.constraints.max_torque_nm
    if lim is not None:
        ax.axhline(lim, color="C3", ls="--", lw=1, label=f"torque limit {lim:g} N m")
    # legend entries for the references: colour = path, marker = law
    for path, col in _PATH_COLOURS.items():
        if any(r["label"].startswith(path) for r in refs):
            ax.plot([], [], "o", mfc="none", mec=col, mew=1.6, label=f"thesis: {path} path")
    for law, mk in _LAW_MARKERS.items():
        if any(r["label"].endswith(law) for r in refs):
            ax.plot([], [], mk, mfc="none", mec="0.3", mew=1.6, label=f"thesis: {law} law")
    # frame the region that matters: up to 2.5 x the torque limit (or the references)
    ref_tau = [r["max_torque"] for r in refs if math.isfinite(r["max_torque"])]
    if lim is not None or ref_tau:
        top = max(2.5 * lim if lim is not None else 0.0, 1.15 * max(ref_tau) if ref_tau else 0.0)
        above = sum(r.metrics["max_torque"] > top for r in done)
        ax.set_ylim(0.0, top)
        if above:
            ax.text(0.01, 0.99, f"{above} trials above {top:.0f} N m not shown", transform=ax.transAxes,
                    va="top", fontsize=7, color="0.4")
    window = case.simulation.hold_time
    ax.set_xlabel(f"total time t_f + settling time [s]  (not settled in the {1e3 * window:g} ms window: "
                  f"t_f + {window:g} s)", fontsize=9)
    ax.set_ylabel("peak actuator torque [N m]")
    tf = case.profile.cycle_time
    ax.set_title(f"{case.name}: designs found vs the thesis's 12 trajectories (t_f = {tf:g} s)", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncols=4, frameon=False)
    return fig


def draw_history(case, res, refs):
    """First objective per trial and the best feasible value so far."""
    from ..study.optimize_problem import METRICS

    obj = res.objectives[0]
    fig = _figure(7.0, 4.0)
    ax = fig.add_subplot()
    done = sorted((r for r in res.rows if r.state == "COMPLETE" and r.metrics), key=lambda r: r.number)
    f = [r for r in done if r.feasible]
    nf = [r for r in done if not r.feasible]
    ax.scatter([r.number for r in nf], [r.metrics[obj] for r in nf], s=9, marker="x", color="0.7", lw=0.8,
               label="infeasible")
    ax.scatter([r.number for r in f], [r.metrics[obj] for r in f], s=10, color="C0", label="feasible")
    best, xs, ys = math.inf, [], []
    for r in done:
        if r.feasible and r.metrics[obj] < best:
            best = r.metrics[obj]
        if math.isfinite(best):
            xs.append(r.number)
            ys.append(best)
    if xs:
        ax.step(xs, ys, where="post", color="k", lw=1.5, label="best feasible so far")
    base = next((r for r in refs if r["label"] == f"{case.path.blend.type} {case.profile.law}"), None)
    if base is not None and obj in base and math.isfinite(base[obj]):
        ax.axhline(base[obj], color="C3", ls="--", lw=1,
                   label=f"thesis {base['label']} at t_f = {case.profile.cycle_time:g} s: {base[obj]:.4g}")
    pruned = sum(r.state == "PRUNED" for r in res.rows)
    ax.set_xlabel(f"trial ({pruned} pruned designs not shown)")
    ax.set_ylabel(f"{obj} [{METRICS[obj]}]")
    ax.set_title(f"{case.name}: optimisation history", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def _residual(path: Path):
    """(t - t_f [s], |X - X_static| [m]) of a design, from its ``simulate`` artefact."""
    from ..artifacts import case_data, read_artifact

    art = read_artifact(path, "simulate")
    t = np.asarray(art["sim/t"])
    dev = np.linalg.norm(np.asarray(art["sim/X_actual"]) - np.asarray(art["sim/X_static"]).reshape(-1, 2)[-1], axis=1)
    t_f = float(art.attrs.get("cycle_time_s", case_data(art.case_yaml)["profile"]["cycle_time"]))
    return t - t_f, dev


def draw_residual(case, res, refs, designs=()):
    """|X - X_static| after t_f of the best design, shaped and unshaped, on a log axis with the
    settle band (``simulation.settle_band``) shaded, so that a band of 20 µm stays visible
    next to a millimetre of vibration: ``designs`` are ``(label, simulate artefact path or
    None, why)``, the best design first (path None: it could not be simulated, ``why`` says
    why; label None: it has no counterpart, ``why``)."""
    from . import style as S

    fig = _figure(7.0, 4.0)
    ax = fig.add_subplot()
    band = float(case.simulation.settle_band)
    if res.best is None:
        ax.text(0.5, 0.5, "no feasible design", ha="center", transform=ax.transAxes)
        return fig
    why, curves = "", []
    for (label, path, reason), (col, ls) in zip(designs, (("C0", "-"), ("C1", "--"))):
        if label is None:
            why = reason
            continue
        if path is None:
            ax.plot([], [], color=col, ls=ls, label=f"{label}: {str(reason)[:60]}")
            continue
        t, dev = _residual(path)
        sel = t >= -0.02
        curves.append((t[sel], dev[sel], col, ls, label))
    top = max([band] + [float(np.max(d)) for _, d, *_ in curves if d.size])
    # a decade below the band and below the smaller design's largest residual after t_f
    peaks = [float(np.max(d[t >= 0])) for t, d, *_ in curves if np.any(t >= 0)]
    floor = max(0.1 * min([band] + [p for p in peaks if p > 0]), top * 1e-5)
    scale, unit = 1e6, "µm"  # the unit of the band, as in the settling panel of ``adeptsim plot``
    for t, dev, col, ls, label in curves:
        ax.semilogy(1e3 * t, scale * np.maximum(dev, floor), color=col, ls=ls, lw=1.1, label=label)
    ax.axhspan(scale * floor, scale * band, **S.SETTLE_SPAN,
               label=f"settle band |X − X$_{{static}}$| ≤ {scale * band:.3g} {unit}")
    ax.axhline(scale * band, color="tab:purple", lw=0.8, ls=":")
    ax.set_ylim(scale * floor, scale * top * 3.0)
    S.plain_log_ticks(ax)
    ax.axvline(0.0, color="0.5", lw=0.8)
    ax.set_xlabel("time after the design's t_f (end of its motion) [ms]")
    ax.set_ylabel(f"|X − X$_{{static}}$| [{unit}] (log)")
    title = f"{case.name}: residual vibration of the best design"
    if why:
        title += f" ({why})"
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="upper right")
    return fig


def draw_all(case, res, refs, out_dir: Path, designs=()) -> list[Path]:
    """Write ``figures/pareto.png``, ``history.png`` and ``residual.png`` in ``out_dir``
    (``designs``: see :func:`draw_residual`)."""
    figs = Path(out_dir) / "figures"
    return [_save(draw_pareto(case, res, refs), figs / "pareto.png"),
            _save(draw_history(case, res, refs), figs / "history.png"),
            _save(draw_residual(case, res, refs, designs), figs / "residual.png")]
