"""Render report tables as Markdown (people) and CSV (scripts)."""

from __future__ import annotations

from ..atomic import write_text

import csv
import io
import math
from pathlib import Path

from .tables.base import Cell, Table


def _num(v: float | None) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    a = abs(v)
    if a == 0:
        return "0"
    if a >= 1000 or a < 1e-3:
        return f"{v:.4g}"
    return f"{v:.5g}"


def cell_md(c: Cell) -> str:
    dev = c.deviation
    d = "" if dev is None else f" ({dev:+.2f} %)"
    if c.ours is not None and c.thesis is not None and c.abs_tol and abs(c.ours - c.thesis) <= c.abs_tol:
        d = f" (|diff| = {abs(c.ours - c.thesis):.2g})"
    return f"{_num(c.ours)} / {_num(c.thesis)}{d}"


def _verdict_text(t: Table) -> str:
    """The verdict without a leading repetition of the status (``differs: ...``)."""
    v = t.verdict
    for word in (t.status, "differs", "qualitative"):
        if v.lower().startswith(word + ":"):
            return v[len(word) + 1:].lstrip()
    return v


def table_md(t: Table, figure_dir: str | None = None, figures: dict[str, str] | None = None) -> str:
    out = [f"### Table {t.id}: {t.title}", ""]
    badge = t.status.upper()
    out.append(f"**Verdict: {badge}.** {_verdict_text(t)}" + (f" (tolerance: {t.tolerance})" if t.tolerance else ""))
    out.append("")
    for b in t.blocks:
        out.append(f"*{b.quantity} [{b.unit}]: ours / thesis (deviation)*")
        out.append("")
        out.append("| | " + " | ".join(b.cols) + " |")
        out.append("|---|" + "---|" * len(b.cols))
        for r, row in zip(b.rows, b.cells):
            out.append(f"| {r} | " + " | ".join(cell_md(c) for c in row) + " |")
        out.append("")
    for n in t.notes:
        out.append(f"- {n}")
    if t.notes:
        out.append("")
    for fid in t.figures:
        if figures and fid in figures:
            out.append(f"![{fid}]({figures[fid]})")
            out.append("")
    return "\n".join(out)


def table_csv(t: Table) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["table", "quantity", "unit", "row", "column", "ours", "thesis", "deviation_pct", "verdict"])
    for b in t.blocks:
        for r, row in zip(b.rows, b.cells):
            for col, c in zip(b.cols, row):
                dev = c.deviation
                w.writerow([t.id, b.quantity, b.unit, r, col,
                            "" if c.ours is None else repr(float(c.ours)),
                            "" if c.thesis is None else repr(float(c.thesis)),
                            "" if dev is None else f"{dev:.4f}", t.status])
    return buf.getvalue()


def summary_md(tables: list[Table]) -> str:
    out = ["| table | title | verdict |", "|---|---|---|"]
    for t in tables:
        out.append(f"| {t.id} | {t.title} | **{t.status}**: {_verdict_text(t)} |")
    return "\n".join(out)


def cell(v, fmt: str, scale: float = 1.0) -> str:
    """A table cell: ``v * scale`` in ``fmt``, a dash where there is no finite value."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    return fmt.format(float(v) * scale)


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (:func:`adeptsim.atomic.write_text`)."""
    write_text(path, text)
