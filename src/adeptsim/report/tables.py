"""The thesis's tables rebuilt from artefacts: the project's value, the thesis's value and the
deviation in every cell, and a verdict per table.

Thesis values come from :mod:`adeptsim.reference` (one reference file) and are used only
here, to compare.  Every builder takes the artefact :class:`~.index.Index` and returns a
:class:`Table`; a table whose artefacts are missing says so in its verdict.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..reference import load as reference
from .index import PATH_NAMES, PROFILE_NAMES, PROFILES, Index

MM = 1e3
UM = 1e6


@dataclass
class Cell:
    ours: float | None
    thesis: float | None
    abs_tol: float = 0.0  # cells within this absolute difference are compared in absolute terms

    @property
    def deviation(self) -> float | None:
        """Relative deviation (ours - thesis) / |thesis| [%]."""
        if self.ours is None or self.thesis is None or not np.isfinite(self.ours) or self.thesis == 0:
            return None
        return 100.0 * (self.ours - self.thesis) / abs(self.thesis)


@dataclass
class Block:
    """One quantity of a table: rows x columns of cells."""

    quantity: str
    unit: str
    rows: list[str]
    cols: list[str]
    cells: list[list[Cell]]


@dataclass
class Table:
    id: str
    title: str
    blocks: list[Block]
    reproduced: bool | None  # True: within tolerance; False: differs; None: qualitative
    verdict: str
    tolerance: str = ""
    notes: list[str] = field(default_factory=list)
    figures: list[str] = field(default_factory=list)

    @property
    def status(self) -> str:
        return {True: "reproduced", False: "differs", None: "qualitative"}[self.reproduced]


def _missing(tid: str, title: str, what: str) -> Table:
    return Table(tid, title, [], False, f"not computed: no {what} artefact in the report's input")


def _within(cells, rel_pct: float, abs_tol: float = 0.0) -> bool:
    ok = True
    for c in cells:
        if c.ours is None or not np.isfinite(c.ours):
            return False
        if abs(c.ours - c.thesis) <= abs_tol:
            continue
        ok &= c.deviation is not None and abs(c.deviation) <= rel_pct
    return ok


def _flat(block: Block, cols: list[str] | None = None):
    return [c for row in block.cells for j, c in enumerate(row) if cols is None or block.cols[j] in cols]


# ----------------------------------------------------------------------------- chapter 2
def _modal_entry(idx: Index, points, load=None):
    for e in reversed(idx.by_stage("modal")):
        j = e.art.json
        if j.get("points") == points and j.get("tool_mass_kg") == 0.0 and j.get("load_n") == load:
            return e
    return None


def table_2_3(idx: Index) -> Table:
    ref = reference()["table_2_3"]
    title = "Natural frequencies at six configurations, no tool mass (AMM)"
    e = _modal_entry(idx, ref["points"])
    if e is None:
        return _missing("2.3", title, "modal (Table 2.3 points, tool mass 0)")
    f = e.art.json["frequencies_hz"]
    rows = [f"[{x:g}, {y:g}]" for x, y in ref["points"]]
    cols = ["f1", "f2", "f3"]
    cells = [[Cell(f[i][k], ref["amm"][i][k]) for k in range(3)] for i in range(len(rows))]
    block = Block("frequency", "Hz", rows, cols, cells)
    ok = _within(_flat(block), 0.1)
    notes = ["The thesis compares the AMM's third frequency with the FEA's 5th or 6th mode. An "
             "independent beam FE model (NOTES.md) shows that FE modes at 1.4-2.1 kHz are mostly bending "
             "modes and axial modes only appear at 4.2-5.1 kHz, so that comparison is between different "
             "physical modes; the FEA column is not a target here."]
    return Table("2.3", title, [block], ok,
                 f"all 18 AMM frequencies within 0.1 %: {'yes' if ok else 'no'}", "0.1 %", notes,
                 ["fig_2_10", "fig_2_11", "fig_2_12", "fig_2_13"])


def _deflection_table(idx: Index, tid: str, key: str, load) -> Table:
    ref = reference()[key]
    title = f"Static end-effector deflection under F = ({load[0]:g}, {load[1]:g}) N (AMM)"
    e = _modal_entry(idx, ref["points"], load)
    if e is None:
        return _missing(tid, title, f"modal (Table {tid} points, --load {load[0]:g},{load[1]:g})")
    d = np.asarray(e.art.json["deflection_m"]) * UM
    rows = [f"[{x:g}, {y:g}]" for x, y in ref["points"]]
    cells = [[Cell(float(d[i][k]), ref["amm"][i][k], 0.01) for k in range(2)] for i in range(len(rows))]
    block = Block("deflection", "um", rows, ["dx", "dy"], cells)
    ok = _within(_flat(block), 0.2, abs_tol=0.01)
    return Table(tid, title, [block], ok,
                 f"all 12 deflections within 0.2 % (or 0.01 um near zero): {'yes' if ok else 'no'}",
                 "0.2 % or 0.01 um")


def table_2_5(idx: Index) -> Table:
    return _deflection_table(idx, "2.5", "table_2_5", [100.0, 0.0])


def table_2_6(idx: Index) -> Table:
    return _deflection_table(idx, "2.6", "table_2_6", [0.0, 100.0])


# ----------------------------------------------------------------------------- chapter 3
def table_3_1(idx: Index) -> Table:
    ref = reference()["table_3_1"]
    title = "Blend length of one corner"

    def length(path: str):
        e = idx.one("path", path=path)
        return None if e is None else e.art.json["blend_length_m"] * MM

    rows = [("Lamé (d = e = 25 mm)", length("lame"), ref["lame"]),
            ("clothoid (d = e = 25 mm)", length("clothoid"), ref["clothoid"]),
            ("polar (d = e = 25 mm)", length("polar"), ref["polar"]),
            ("extended Lamé (d = 25, e = 44.5 mm)", length("lame_ext_3_1"), ref["extended_lame"]),
            ("extended clothoid (d = 25, e = 44 mm; thesis e = 44.5 mm)", length("clothoid_ext"),
             ref["extended_clothoid"])]
    if all(r[1] is None for r in rows):
        return _missing("3.1", title, "path")
    block = Block("blend length", "mm", [r[0] for r in rows], ["length"],
                  [[Cell(r[1], r[2])] for r in rows])
    exact = [block.cells[i][0] for i in (0, 2, 3)]
    ok = all(c.ours is not None and abs(c.ours - c.thesis) <= 0.01 for c in exact)
    clo = block.cells[1][0]
    notes = [
        f"Symmetric clothoid: exact Fresnel integrals (scipy.special.fresnel, eq. 3.2 normalisation) "
        f"give {clo.ours:.3f} mm, not 41.333 mm; 41.998 mm is what the total path lengths of "
        "Tables 4.3 and 4.12 imply, so the printed 41.333 mm is inconsistent with the rest of the "
        "thesis (NOTES.md)." if clo.ours is not None else "clothoid not computed",
        "Extended clothoid: e = 44.5 mm lies beyond the ray-length ratio limit of the unsymmetric pair "
        "(eqs. 3.12-3.13; `adeptsim path` refuses it and names the largest admissible e), so the "
        "project evaluates e = 44 mm, the value section 4.4 uses.",
    ]
    return Table("3.1", title, [block], ok,
                 "Lamé, polar and extended Lamé within 0.01 mm: " + ("yes" if ok else "no")
                 + "; clothoid rows differ for the reasons below", "0.01 mm", notes, ["fig_3_5", "fig_3_6"])


def _matrix(idx: Index, stage: str, study: str, paths: list[str], getter) -> list[list[float | None]]:
    out = []
    for law in PROFILES:
        row = []
        for p in paths:
            e = idx.one(stage, study=study, path=p, law=law)
            row.append(None if e is None else getter(e))
        out.append(row)
    return out


def _block(quantity, unit, paths, ours, thesis) -> Block:
    return Block(quantity, unit, [PROFILE_NAMES[p] for p in PROFILES], [PATH_NAMES[p] for p in paths],
                 [[Cell(ours[i][j], thesis[i][j]) for j in range(len(paths))] for i in range(len(PROFILES))])


def table_3_4(idx: Index) -> Table:
    ref = reference()["table_3_4"]
    paths = ["lame", "clothoid", "polar"]
    title = "Peak task-space speed and acceleration, t_f = 1 s"
    speed = _matrix(idx, "profile", "ch3", paths, lambda e: e.art.json["max_speed_m_s"])
    acc = _matrix(idx, "profile", "ch3", paths, lambda e: e.art.json["max_accel_m_s2"])
    if all(v is None for r in speed for v in r):
        return _missing("3.4", title, "chapter 3 profile")
    bs = _block("speed", "m/s", paths, speed, ref["speed"])
    ba = _block("acceleration", "m/s^2", paths, acc, ref["accel"])
    lp = ["Lamé", "polar"]
    polar18 = ba.cells[3][2]
    strict = [c for c in _flat(bs, lp) + _flat(ba, lp) if c is not polar18]
    ok = _within(strict, 0.5) and _within([polar18], 1.5)
    clo = [abs(c.deviation) for c in _flat(bs, ["clothoid"]) + _flat(ba, ["clothoid"]) if c.deviation is not None]
    notes = ["Speed = s' L_total, acceleration = |T s'' L_total + kappa N (s' L_total)^2|, both found "
             "analytically (refined between samples), not on the sample grid.",
             f"Clothoid column: deviations up to {max(clo):.1f} % because the thesis's clothoid length "
             "(Table 3.1, 41.333 mm) is not what exact Fresnel integrals give (41.998 mm)."
             if clo else "clothoid column not computed"]
    return Table("3.4", title, [bs, ba], ok,
                 "Lamé and polar within 0.5 % (polar 1/8 trapezoid within 1.5 %): " + ("yes" if ok else "no"),
                 "0.5 % (1.5 % polar 1/8)", notes, ["fig_3_7", "fig_3_8", "fig_3_9", "fig_3_10"])


def table_3_5(idx: Index) -> Table:
    ref = reference()["table_3_5"]
    paths = ["lame", "clothoid", "polar"]
    title = "Peak actuated joint rate and acceleration, t_f = 1 s (rigid IK)"
    rate = _matrix(idx, "ik", "ch3", paths, lambda e: max(e.art.json["max_joint_rate_rad_s"]))
    acc = _matrix(idx, "ik", "ch3", paths, lambda e: max(e.art.json["max_joint_accel_rad_s2"]))
    if all(v is None for r in rate for v in r):
        return _missing("3.5", title, "chapter 3 ik")
    notes = ["NOTES.md: no reachable placement of the cycle with the Table 2.2 geometry gives a peak "
             "joint rate below 1.38 rad/s, while the table lists 0.84 rad/s (a 0.84 m/s end effector on a "
             "0.24 m proximal link already needs about 3.5 rad/s). The table cannot be reproduced and was "
             "not tuned to. The profile ranking of the accelerations (1/8 > poly7 > 1/4 > bang-bang) and "
             "the path ranking of the rates (Lamé > clothoid > polar) agree with the thesis."]
    return Table("3.5", title, [_block("joint rate", "rad/s", paths, rate, ref["rate"]),
                                _block("joint acceleration", "rad/s^2", paths, acc, ref["accel"])],
                 False, "not reproducible with the thesis geometry (see note)", "", notes,
                 ["fig_3_11", "fig_3_12", "fig_3_13", "fig_3_14", "fig_3_15", "fig_3_16"])


CH2_CH3 = [table_2_3, table_2_5, table_2_6, table_3_1, table_3_4, table_3_5]


ALL_TABLES = CH2_CH3
