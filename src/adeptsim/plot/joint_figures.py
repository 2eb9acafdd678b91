"""Thesis figures of the rigid inverse kinematics (chapter 3): actuated joint trajectories and
their spectra on one path (figures 3.11-3.13) and spectra overlays of several paths, cycle
times or blend lengths (3.14-3.16), drawn from ``ik`` artefacts (conventions of :mod:`.common`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np
from matplotlib.figure import Figure

from . import style as S
from .common import labels_for, load_all, public

__all__ = ["fig_joint_space", "fig_spectra_compare"]

_JOINT_FIGURES = {"lame": "3.11", "clothoid": "3.12", "polar": "3.13"}
_ACT = (0, 2)  # columns of joints/q* holding the actuated q11, q21
_ACT_NAMES = ("11", "21")
_ACT_SIDE = ("left", "right")


def _psd_axes(ax, f, P, fmax, **st):
    m = (f <= fmax) & (P > 0)
    ax.semilogy(f[m], P[m], **st)


def _mark_hz(ax, mark_hz):
    if not mark_hz:
        return
    for k, fk in enumerate(mark_hz):
        ax.axvline(float(fk), color="0.35", ls=(0, (1, 2)), lw=1.0,
                   label="natural frequencies" if k == 0 else None)


def _psd_ylim(ax, arts, col, fmax):
    vals = []
    for a in arts:
        f, P = a["spectrum/f"], a["spectrum/psd_qdd_a"][:, col]
        m = (f <= fmax) & (P > 0)
        vals.append(P[m])
    v = np.concatenate(vals)
    top = float(np.max(v))
    bottom = max(float(np.min(v)), top * 1e-14)
    ax.set_ylim(bottom / 3.0, top * 5.0)


@S.styled
def _draw_joint_space(ik_artifacts, labels=None, *, fmax: float = 1000.0, mark_hz: Sequence[float] | None = None,
                      figure: str | None = None, title: str | None = None) -> Figure:
    arts = load_all(ik_artifacts, "ik")
    cases = [S.case_of(a) for a in arts]
    groups = S.varying(cases) or ["law"]
    names = labels_for(arts, labels, default=("law",))
    if figure is None and len({c["path"]["blend"]["type"] for c in cases}) == 1:
        figure = S.blend_figure(cases[0], _JOINT_FIGURES)
    fig = Figure(figsize=(10.5, 8.6), layout="constrained")
    axs = fig.subplots(3, 2)
    for j in range(2):
        axs[0, j].sharex(axs[1, j])
    for k in range(3):  # left and right actuators on the same scales
        axs[k, 1].sharey(axs[k, 0])
    for i, (a, name) in enumerate(zip(arts, names)):
        st = S.style_for(cases, i, groups)
        t = a["joints/t"]
        f, P = a["spectrum/f"], a["spectrum/psd_qdd_a"]
        for j, col in enumerate(_ACT):
            lab = name if j == 0 else None
            axs[0, j].plot(t, a["joints/qd"][:, col], label=lab, **st)
            axs[1, j].plot(t, a["joints/qdd"][:, col], label=lab, **st)
            _psd_axes(axs[2, j], f, P[:, j], fmax, label=lab, **st)
    w = arts[0].attrs.get("welch")
    for j in range(2):
        n, side = _ACT_NAMES[j], _ACT_SIDE[j]
        axs[0, j].set_ylabel(rf"$\dot q_{{{n}}}$ [rad/s]")
        axs[1, j].set_ylabel(rf"$\ddot q_{{{n}}}$ [rad/s²]")
        axs[1, j].set_xlabel("time t [s]")
        axs[2, j].set_ylabel(rf"PSD of $\ddot q_{{{n}}}$ [(rad/s²)²/Hz]")
        axs[2, j].set_xlabel("frequency f [Hz]")
        axs[2, j].set_xlim(0.0, fmax)
        axs[0, j].set_title(f"({'ab'[j]}) {side} actuator q{n}: joint rate")
        axs[1, j].set_title(f"({'cd'[j]}) {side} actuator q{n}: joint acceleration")
        axs[2, j].set_title(f"({'ef'[j]}) {side} actuator q{n}: power spectral density")
        _psd_ylim(axs[2, j], arts, j, fmax)
        _mark_hz(axs[2, j], mark_hz)
        for k in (0, 1):
            axs[k, j].set_xlim(float(arts[0]["joints/t"][0]), float(max(a["joints/t"][-1] for a in arts)))
    axs[0, 0].legend(loc="best", fontsize=7.5)
    if mark_hz:
        axs[2, 0].legend(loc="upper right", fontsize=7.5)
    note = ""
    if isinstance(w, str):
        import json

        w = json.loads(w)
    if isinstance(w, dict):
        note = f" (Welch, Hann, {float(w.get('resolution_hz', 0)):g} Hz resolution)"
    S.suptitle(fig, title or S.thesis_title(
        f"Actuated joint trajectories on the {S.common_path(cases)} path and their spectra{note}", figure))
    return fig


@public(_draw_joint_space, 1)
def fig_joint_space(ik_artifacts, out, labels=None, *, fmax: float = 1000.0, mark_hz: Sequence[float] | None = None,
                    figure: str | None = None, title: str | None = None) -> Path:
    """Actuated joint rates [rad/s], accelerations [rad/s^2] against time and the PSD of the
    accelerations [(rad/s^2)^2/Hz, log] up to ``fmax`` [Hz], left and right actuators
    (thesis figures 3.11 Lamé, 3.12 clothoid, 3.13 polar).  ``mark_hz``: natural
    frequencies to draw as vertical lines on the spectra."""


def _compare_figure(groups: Sequence[str]) -> tuple[str | None, str]:
    if groups == ["blend"]:
        return "3.14", "geometric paths"
    if groups == ["cycle_time"]:
        return "3.15", "cycle times"
    if groups == ["rays"]:
        return "3.16", "blend lengths"
    return None, ", ".join(groups) or "trajectories"


@S.styled
def _draw_spectra_compare(ik_artifacts, labels=None, *, actuators: Sequence[int] = (0,), fmax: float = 1000.0,
                          mark_hz: Sequence[float] | None = None, figure: str | None = None,
                          title: str | None = None) -> Figure:
    arts = load_all(ik_artifacts, "ik")
    cases = [S.case_of(a) for a in arts]
    groups = S.varying(cases)
    names = labels_for(arts, labels)
    auto_fig, what = _compare_figure(groups)
    figure = auto_fig if figure is None else figure
    actuators = list(actuators)
    fig = Figure(figsize=(8.0 + 5.0 * (len(actuators) - 1), 5.2), layout="constrained")
    axs = np.atleast_1d(fig.subplots(1, len(actuators), sharey=True, squeeze=False)[0])
    for i, (a, name) in enumerate(zip(arts, names)):
        st = S.style_for(cases, i, groups)
        f, P = a["spectrum/f"], a["spectrum/psd_qdd_a"]
        for ax, j in zip(axs, actuators):
            _psd_axes(ax, f, P[:, j], fmax, label=name, **st)
    common = []
    if "blend" not in groups and "rays" not in groups:
        common.append(S.blend_label(cases[0]))
    elif "blend" not in groups:
        common.append(S.blend_name(cases[0]))
    if "law" not in groups:
        common.append(S.law_label(cases[0]))
    if "cycle_time" not in groups:
        common.append(f"$t_f$ = {float(cases[0]['profile']['cycle_time']):g} s")
    for ax, j in zip(axs, actuators):
        n = _ACT_NAMES[j]
        ax.set_xlim(0.0, fmax)
        _psd_ylim(ax, arts, j, fmax)
        _mark_hz(ax, mark_hz)
        ax.set_xlabel("frequency f [Hz]")
        ax.set_ylabel(rf"PSD of $\ddot q_{{{n}}}$ [(rad/s²)²/Hz]")
        ax.set_title(f"{_ACT_SIDE[j]} actuator q{n}" + (f"; {', '.join(common)}" if common else ""))
        ax.legend(loc="upper right")
    S.suptitle(fig, title or S.thesis_title(
        f"Spectral content of the actuated joint accelerations for several {what}", figure))
    return fig


@public(_draw_spectra_compare, 2)
def fig_spectra_compare(ik_artifacts, labels, out, *, actuators: Sequence[int] = (0,), fmax: float = 1000.0,
                        mark_hz: Sequence[float] | None = None, figure: str | None = None,
                        title: str | None = None) -> Path:
    """PSD overlays [(rad/s^2)^2/Hz, log] of the actuated joint accelerations of several ``ik``
    artefacts: paths (thesis figure 3.14), cycle times (3.15) or blend lengths (3.16); the
    figure id is chosen from what differs among the cases.  ``labels=None`` builds them from
    the cases.  ``actuators``: 0 = left q11, 1 = right q21 (the symmetric cycle gives the same
    spectrum for both)."""
