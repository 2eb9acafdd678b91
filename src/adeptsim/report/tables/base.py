"""What every thesis table is made of: cells (ours, the thesis's, the deviation), blocks of
cells, the table with its verdict, and the checks against a tolerance."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..index import PATH_NAMES, PROFILE_NAMES, PROFILES, Index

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
    partial: bool = False  # reproduced within its tolerance on a stated part of the table only
    #: cells compared against a tolerance that have no artefact (``ours`` missing) while every
    #: computed one is within it: the table is "incomplete", not "differs"
    missing: int = 0
    #: False: too few of its cells computed to compare (or rank) anything (:func:`too_few`)
    enough: bool = True

    @property
    def status(self) -> str:
        if not self.enough or (self.missing and self.reproduced is not None):
            return "incomplete"
        if self.reproduced and self.partial:
            return "partly reproduced"
        return {True: "reproduced", False: "differs", None: "qualitative"}[self.reproduced]


def completeness(t: Table, checked: list[Cell], ok_present: bool) -> Table:
    """Mark ``t`` incomplete when the cells ``checked`` against its tolerance are all within it
    where computed but some were not computed; the verdict says how many."""
    missing = sum(c.ours is None for c in checked)
    if missing and ok_present:
        t.missing = missing
        t.verdict = (f"{len(checked) - missing} of {len(checked)} compared cells computed, all within the "
                     f"tolerance; the other cells need their cases run (`adeptsim reproduce` runs them all)")
    return t


#: Fewer computed cells than this fraction of a table's: nothing is compared, ranked or correlated.
MIN_COMPUTED_FRACTION = 0.5


def too_few(t: Table, cells: list[Cell]) -> Table:
    """Mark ``t`` incomplete when fewer than ``MIN_COMPUTED_FRACTION`` of ``cells`` (one cell per
    run of the table) are computed: its verdict says how many and that this is not enough to
    compare; the notes that rank or correlate the runs are dropped."""
    done = sum(c.ours is not None for c in cells)
    if cells and done < MIN_COMPUTED_FRACTION * len(cells):
        t.enough, t.missing = False, len(cells) - done
        t.verdict = (f"{done} of {len(cells)} cells computed; not enough to compare (the other cells need "
                     f"their cases run: `adeptsim reproduce` runs them all)")
        t.notes = []
    return t


def not_computed(tid: str, title: str, what: str) -> Table:
    return Table(tid, title, [], False, f"not computed: no {what} artefact in the report's input")


def within(cells, rel_pct: float, abs_tol: float = 0.0, present_only: bool = False) -> bool:
    """Every cell within ``rel_pct`` % of the thesis (or ``abs_tol`` absolute); a missing cell
    fails, unless ``present_only`` (then only the computed cells are judged)."""
    if present_only:
        cells = [c for c in cells if c.ours is not None]
    ok = True
    for c in cells:
        if c.ours is None or not np.isfinite(c.ours):
            return False
        if abs(c.ours - c.thesis) <= abs_tol:
            continue
        ok &= c.deviation is not None and abs(c.deviation) <= rel_pct
    return ok


def flat(block: Block, cols: list[str] | None = None):
    return [c for row in block.cells for j, c in enumerate(row) if cols is None or block.cols[j] in cols]



def matrix(idx: Index, stage: str, study: str, paths: list[str], getter) -> list[list[float | None]]:
    out = []
    for law in PROFILES:
        row = []
        for p in paths:
            e = idx.one(stage, study=study, path=p, law=law)
            row.append(None if e is None else getter(e))
        out.append(row)
    return out


def matrix_block(quantity, unit, paths, ours, thesis) -> Block:
    return Block(quantity, unit, [PROFILE_NAMES[p] for p in PROFILES], [PATH_NAMES[p] for p in paths],
                 [[Cell(ours[i][j], thesis[i][j]) for j in range(len(paths))] for i in range(len(PROFILES))])
