"""Chapter 2 tables from ``modal`` artefacts: natural frequencies at six configurations
(Table 2.3) and the static end-effector deflection under a load (Tables 2.5, 2.6)."""

from __future__ import annotations

import numpy as np

from ...reference import load as reference
from ..index import Index
from .base import UM, Block, Cell, Table, flat, not_computed, within


def _modal_entry(idx: Index, points, load=None):
    for e in reversed(idx.by_stage("modal")):
        j = e.art.json
        if j.get("points") == points and j.get("payload_kg") == 0.0 and j.get("load_n") == load:
            return e
    return None


def table_2_3(idx: Index) -> Table:
    ref = reference()["table_2_3"]
    title = "Natural frequencies at six configurations, no tool mass (AMM)"
    e = _modal_entry(idx, ref["points"])
    if e is None:
        return not_computed("2.3", title, "modal (Table 2.3 points, tool mass 0)")
    f = e.art.json["frequencies_hz"]
    rows = [f"[{x:g}, {y:g}]" for x, y in ref["points"]]
    cols = ["f1", "f2", "f3"]
    cells = [[Cell(f[i][k], ref["amm"][i][k]) for k in range(3)] for i in range(len(rows))]
    block = Block("frequency", "Hz", rows, cols, cells)
    ok = within(flat(block), 0.1)
    notes = ["The thesis compares the AMM's third frequency with the FEA's 5th or 6th mode. An "
             "independent beam FE model (docs/thesis_account.md) shows that FE modes at 1.4-2.1 kHz are mostly bending "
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
        return not_computed(tid, title, f"modal (Table {tid} points, --load {load[0]:g},{load[1]:g})")
    d = np.asarray(e.art.json["deflection_m"]) * UM
    rows = [f"[{x:g}, {y:g}]" for x, y in ref["points"]]
    cells = [[Cell(float(d[i][k]), ref["amm"][i][k], 0.01) for k in range(2)] for i in range(len(rows))]
    block = Block("deflection", "um", rows, ["dx", "dy"], cells)
    ok = within(flat(block), 0.2, abs_tol=0.01)
    return Table(tid, title, [block], ok,
                 f"all 12 deflections within 0.2 % (or 0.01 um near zero): {'yes' if ok else 'no'}",
                 "0.2 % or 0.01 um")


def table_2_5(idx: Index) -> Table:
    return _deflection_table(idx, "2.5", "table_2_5", [100.0, 0.0])


def table_2_6(idx: Index) -> Table:
    return _deflection_table(idx, "2.6", "table_2_6", [0.0, 100.0])
