"""The runs of a simulation set superposed in one figure: their order, colour (motion law) and
line style (path), the legend below the panels, the thesis set they belong to and the marks of
t_f, the hold window and the jumps of the desired acceleration."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from .. import style as S
from ..common import load_all


def cases_of(arts) -> list[dict]:
    return [S.case_of(a) for a in arts]


def path_key(case: dict) -> tuple:
    b = case.get("path", {}).get("blend", {})
    return (b.get("type", "?"), round(float(b.get("d", 0.0)), 9), round(float(b.get("e", 0.0)), 9))


def law_key(case: dict) -> tuple:
    return (case.get("profile", {}).get("law"), S.accel_fraction(case))


def _payload(case: dict) -> float:
    return float(case.get("payload", 0.0))


def _cycle_time(case: dict) -> float:
    return float(case["profile"]["cycle_time"])


def _extended(case: dict) -> bool:
    b = case["path"]["blend"]
    return b.get("type") != "sharp" and abs(float(b["d"]) - float(b["e"])) > 1e-12


def path_styles(cases: Sequence[dict]) -> dict[tuple, dict]:
    """Path key -> {"ls", "label", "order"} for the paths among ``cases`` (thesis line styles)."""
    keys = sorted({path_key(c) for c in cases},
                  key=lambda k: (S.BLEND_ORDER.index(k[0]) if k[0] in S.BLEND_ORDER else 9, k[0], k[2] - k[1], k[2]))
    first = {c_key: next(c for c in cases if path_key(c) == c_key) for c_key in keys}
    out: dict[tuple, dict] = {}
    for n, k in enumerate(keys):
        same = [kk for kk in keys if kk[0] == k[0]]
        c = first[k]
        base = same.index(k) == 0
        ls = S.BLEND_LINESTYLES.get(k[0], "-") if base else S.EXT_LINESTYLES.get(k[0], (0, (2, 2)))
        label = S.blend_label(c) if len(same) > 1 or len(keys) > 3 else S.blend_name(c)
        out[k] = {"ls": ls, "label": label, "order": n}
    return out


def law_styles(cases: Sequence[dict]) -> dict[tuple, dict]:
    """Law key -> {"color", "label"} for the laws among ``cases`` (one colour per law)."""
    order = list(S.LAW_COLOURS)
    keys = sorted({law_key(c) for c in cases},
                  key=lambda k: (order.index(k) if k in order else 9, str(k)))
    out = {}
    for i, k in enumerate(keys):
        c = next(c for c in cases if law_key(c) == k)
        out[k] = {"color": S.law_colour(c, i), "label": S.law_label(c)}
    return out


def run_style(case: dict, paths: dict, laws: dict, **kw) -> dict:
    st = {"color": laws[law_key(case)]["color"], "linestyle": paths[path_key(case)]["ls"], "lw": S.RUN_LW}
    st.update(kw)
    return st


def draw_order(arts, cases):
    """Draw order: laws, then paths (so that each law's runs sit together in z)."""
    paths, laws = path_styles(cases), law_styles(cases)
    lk = list(laws)
    idx = sorted(range(len(arts)), key=lambda i: (lk.index(law_key(cases[i])), paths[path_key(cases[i])]["order"]))
    return [arts[i] for i in idx], [cases[i] for i in idx]


def load_runs(sim_artifacts):
    """The ``simulate`` artefacts in draw order with their cases and path / law keys."""
    arts = load_all(sim_artifacts, "simulate")
    arts, cases = draw_order(arts, cases_of(arts))
    return arts, cases, path_styles(cases), law_styles(cases)


def _invisible() -> Line2D:
    return Line2D([], [], color="none", lw=0)


def legend_below(fig: Figure, columns: Sequence[tuple[str, Sequence[tuple[Any, str]]]], fontsize: float = 7.5):
    """One figure legend below the panels, one column per key: ``columns`` are (header,
    [(proxy artist, label), ...]); headers are set in bold."""
    columns = [(h, list(e)) for h, e in columns if e]
    rows = max(len(e) for _, e in columns) + 1
    handles, labels, heads = [], [], set()
    for head, entries in columns:
        handles.append(_invisible())
        labels.append(head)
        heads.add(len(labels) - 1)
        for h, lab in entries:
            handles.append(h)
            labels.append(lab)
        for _ in range(rows - 1 - len(entries)):
            handles.append(_invisible())
            labels.append("")
    leg = fig.legend(handles, labels, loc="outside lower center", ncol=len(columns), fontsize=fontsize,
                     handlelength=3.2, columnspacing=1.6, frameon=True)
    for i, txt in enumerate(leg.get_texts()):
        if i in heads:
            txt.set_fontweight("bold")
    return leg


def key_columns(cases: Sequence[dict], extras: Sequence[tuple[Any, str]] = (), *, colour_by_path: bool = False):
    paths, laws = path_styles(cases), law_styles(cases)
    cols = []
    if colour_by_path:
        cols.append(("path", [(Line2D([], [], color=f"C{p['order'] % 10}", ls=p["ls"], lw=1.4), p["label"])
                              for p in paths.values()]))
    else:
        if len(laws) > 1 or len(paths) == 1:
            cols.append(("motion law (colour)", [(Line2D([], [], color=v["color"], lw=1.8), v["label"])
                                                 for v in laws.values()]))
        if len(paths) > 1 or len(laws) == 1:
            cols.append(("path (line style)", [(Line2D([], [], color="k", ls=v["ls"], lw=1.1), v["label"])
                                               for v in paths.values()]))
    if extras:
        cols.append(("marks", list(extras)))
    return cols


def set_of(cases: Sequence[dict]) -> int | None:
    """Simulation set of the thesis (1-4) these cases belong to, from payload and t_f."""
    ms = {round(_payload(c), 6) for c in cases}
    tfs = {round(_cycle_time(c), 6) for c in cases}
    if ms == {0.1} and tfs == {0.3}:
        return 1
    if ms == {6.0} and tfs == {0.43}:
        return 4 if any(_extended(c) for c in cases) else 2
    if ms == {6.0} and tfs == {0.215}:
        return 3
    return None


def auto_figure(cases, table: dict[int, str]) -> str | None:
    return table.get(set_of(cases))


def conditions(cases: Sequence[dict]) -> str:
    ms = sorted({_payload(c) for c in cases})
    tfs = sorted({_cycle_time(c) for c in cases})
    m = ", ".join(f"{x * 1e3:g} g" if x < 1 else f"{x:g} kg" for x in ms)
    t = ", ".join(f"{x:g}" for x in tfs)
    n = len(cases)
    return f"payload {m}, $t_f$ = {t} s ({n} run{'s' if n != 1 else ''})"


def tf_of(a) -> float:
    return float(a.attrs["cycle_time_s"])


def _jump_times(a) -> np.ndarray:
    """Times of the jumps of the desired acceleration (repeated time nodes), t_f excluded."""
    t = a["sim/t"]
    j = t[1:][np.diff(t) == 0.0]
    return j[np.abs(j - tf_of(a)) > 1e-12]


def mark_tf(ax, arts, label: bool = False) -> None:
    tmax = max(float(a["sim/t"][-1]) for a in arts)
    for k, tf in enumerate(sorted({round(tf_of(a), 12) for a in arts})):
        ax.axvline(tf, **S.TF_LINE)
        if k == 0:
            ax.axvspan(tf, tmax, **S.HOLD_SPAN)
            ax.annotate("$t_f$", (tf, 1.0), xycoords=("data", "axes fraction"), xytext=(3, -3),
                        textcoords="offset points", ha="left", va="top", fontsize=8)


def tf_extras() -> list[tuple[Any, str]]:
    return [(Line2D([], [], **{k: v for k, v in S.TF_LINE.items() if k != "zorder"}), "$t_f$ (end of the motion)"),
            (Patch(color="0.5", alpha=0.2, lw=0), "hold at the place point")]


def desired_extra() -> tuple[Any, str]:
    return (Line2D([], [], **{k: v for k, v in S.DESIRED.items() if k not in ("zorder", "solid_capstyle")}),
            "desired (grey, wide)")


def mark_jumps(ax, arts, cases, laws) -> bool:
    """▼ at the top of ``ax`` at the acceleration jumps of each law (one mark per law and time)."""
    seen: set = set()
    any_mark = False
    for a, c in zip(arts, cases):
        col = laws[law_key(c)]["color"]
        for tj in _jump_times(a):
            key = (col, round(float(tj), 9))
            if key in seen:
                continue
            seen.add(key)
            ax.plot([tj], [1.0], transform=ax.get_xaxis_transform(), ls="none", marker="v", ms=5, mfc=col,
                    mec="k", mew=0.4, clip_on=False, zorder=6)
            any_mark = True
    return any_mark


def jump_extra() -> tuple[Any, str]:
    return (Line2D([], [], ls="none", marker="v", ms=5, mfc="0.6", mec="k", mew=0.4),
            "jump of the desired acceleration (law colour)")


def xlim_t(ax, arts) -> None:
    ax.set_xlim(float(min(a["sim/t"][0] for a in arts)), float(max(a["sim/t"][-1] for a in arts)))
