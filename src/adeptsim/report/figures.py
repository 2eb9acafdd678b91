"""Pick the artefacts of each thesis figure out of a report's index and draw them.

Only figures whose artefacts are all present are drawn; each is drawn from artefacts only.
Chapter 2-3 figures and figures 4.2, 4.9 come from :data:`~adeptsim.plot.registry.FIGURES`; the
simulation figures 4.3-4.8 and 4.10-4.18 from :data:`~adeptsim.plot.registry.SIM_FIGURES`, each over
the 12 ``simulate`` runs of its set (3 paths x 4 motion laws; figure 4.18: the poly7 runs of
set 4's four paths).  The ``modal --along`` runs of sets 1 and 2, when present, shade the
natural-frequency bands in the spectra (figures 4.7, 4.14, 4.18).
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from ..plot.registry import FIGURES, SIM_FIGURES
from .index import PROFILES, Index
from .tables.simulation import SET_PATHS

#: Chapter-4 figure id -> (simulation set, which runs): "all" = the set's paths x 4 laws,
#: "poly7" = the 7th-degree polynomial on each of the set's paths (figure 4.18, section 4.4).
SIM_SELECTION = {
    "fig_4_3": ("set1", "all"), "fig_4_4": ("set1", "all"), "fig_4_5": ("set1", "all"),
    "fig_4_6": ("set1", "all"), "fig_4_7": ("set1", "all"), "fig_4_8": ("set1", "all"),
    "fig_4_10": ("set2", "all"), "fig_4_11": ("set2", "all"), "fig_4_12": ("set2", "all"),
    "fig_4_13": ("set2", "all"), "fig_4_14": ("set2", "all"), "fig_4_15": ("set2", "all"),
    "fig_4_16": ("set3", "all"), "fig_4_17": ("set3", "all"), "fig_4_18": ("set4", "poly7"),
}
#: Figures that shade the natural-frequency bands along the cycle: payload [kg] of the
#: ``modal --along`` runs to use (set 4 shares set 2's payload and cycle time).
_ALONG_PAYLOAD = {"fig_4_7": 0.1, "fig_4_14": 6.0, "fig_4_18": 6.0}


def _close(a, b) -> bool:
    return abs(float(a) - float(b)) < 1e-9


def _first(entries):
    return entries[0].art if entries else None


def _along(idx: Index, payload: float) -> list:
    """The ``modal --along`` artefacts (lame, clothoid, polar) at ``payload`` [kg] that are present."""
    out = []
    for p in ("lame", "clothoid", "polar"):
        found = [e for e in idx.find("modal", path=p) if "along_band_hz" in e.art.json
                 and _close(e.case["payload"], payload)]
        if found:
            out.append(found[-1].art)
    return out


def _select_sim(idx: Index) -> dict[str, tuple[list, dict]]:
    """Chapter-4 figure id -> (simulate artefacts, kwargs) for every set whose runs are all present."""
    sel: dict[str, tuple] = {}
    for fid, (study, which) in SIM_SELECTION.items():
        laws = PROFILES if which == "all" else (which,)
        entries = [idx.one("simulate", study=study, path=p, law=law) for p in SET_PATHS[study] for law in laws]
        if not all(entries):
            continue
        kw: dict = {}
        if fid in _ALONG_PAYLOAD and (along := _along(idx, _ALONG_PAYLOAD[fid])):
            kw["modal"] = along
        sel[fid] = ([e.art for e in entries], kw)
    return sel


def _select(idx: Index) -> dict[str, tuple[list, dict]]:
    """figure id -> (positional artefact list or single artefact, extra kwargs)."""
    sel: dict[str, tuple] = {}
    grids = {}
    for e in idx.by_stage("modal"):
        j = e.art.json
        if "grid" in j:
            grids.setdefault(float(j["payload_kg"]), e.art)
    if 0.0 in grids:
        for fid in ("fig_2_10", "fig_2_11", "fig_2_12"):
            sel[fid] = (grids[0.0], {})
    if all(m in grids for m in (0.0, 1.0, 10.0, 100.0)):
        sel["fig_2_13"] = ([grids[m] for m in (0.0, 1.0, 10.0, 100.0)], {})

    def paths(labels, study="ch3"):
        arts = [_first(idx.find("path", study=study, path=p)) for p in labels]
        return arts if all(arts) else None

    if (a := paths(["lame", "clothoid", "polar"])):
        sel["fig_3_5"] = (a, {})
    ext = [_first(idx.find("path", path=p)) for p in ("lame_ext_3_1", "clothoid_ext")]
    if all(ext):
        sel["fig_3_6"] = (ext, {})

    def per_law(stage, path):
        arts = [_first(idx.find(stage, study="ch3", path=path, law=law)) for law in PROFILES]
        return arts if all(arts) else None

    if (a := per_law("profile", "lame")):
        sel["fig_3_7"] = (a, {})
    for p, task, joint in (("lame", "fig_3_8", "fig_3_11"), ("clothoid", "fig_3_9", "fig_3_12"),
                           ("polar", "fig_3_10", "fig_3_13")):
        if (a := per_law("profile", p)):
            sel[task] = (a, {})
        if (a := per_law("ik", p)):
            sel[joint] = (a, {})
    a = [_first(idx.find("ik", study="ch3", path=p, law="poly7")) for p in ("lame", "clothoid", "polar")]
    if all(a):
        sel["fig_3_14"] = (a, {"labels": None})
    by_tf = []
    for tf in (1.0, 0.5, 0.25):
        found = [e for e in idx.find("ik", path="lame", law="poly7")
                 if e.case["name"] == "ch3" and _close(e.case["profile"]["cycle_time"], tf)]
        by_tf.append(_first(found))
    if all(by_tf):
        sel["fig_3_15"] = (by_tf, {"labels": None})
    by_d = [_first(idx.find("ik", study="ch3", path=p, law="poly7"))
            for p in ("lame", "lame_d12.5_e12.5", "lame_d6.25_e6.25")]
    if all(by_d):
        sel["fig_3_16"] = (by_d, {"labels": None})
    for fid, payload in (("fig_4_2", 0.1), ("fig_4_9", 6.0)):
        along = []
        for p in ("lame", "clothoid", "polar"):
            found = [e for e in idx.find("modal", path=p) if "along_band_hz" in e.art.json
                     and _close(e.case["payload"], payload)]
            along.append(_first(found))
        if all(along):
            sel[fid] = (along, {"labels": None})
    sel.update(_select_sim(idx))
    return sel


def draw_report_figures(idx: Index, out_dir: Path, log: Callable[[str], None] | None = None,
                        progress: Callable[[float], None] | None = None) -> dict[str, Path]:
    """Draw every figure whose artefacts are in ``idx``; return figure id -> PNG path.
    ``progress(fraction)`` is called after each figure."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    done: dict[str, Path] = {}
    selected = sorted(_select(idx).items())
    for i, (fid, (arts, kw)) in enumerate(selected):
        if progress is not None:
            progress(i / max(len(selected), 1))
        target = out_dir / f"{fid}.png"
        kw = dict(kw)
        if fid in SIM_FIGURES:
            done[fid] = SIM_FIGURES[fid](arts, target, **kw)
        elif "labels" in kw:
            done[fid] = FIGURES[fid](arts, kw.pop("labels"), target, **kw)
        else:
            done[fid] = FIGURES[fid](arts, target, **kw)
    if progress is not None:
        progress(1.0)
    if log:
        log(f"drew {len(done)} figures in {out_dir}")
    return done
