"""Build ``REPORT.md`` and per-table CSVs over a set of artefacts."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Callable

from .. import __version__
from .index import Index, build_index
from .render import summary_md, table_csv, table_md, write_atomic
from .tables import ALL_TABLES
from .tables.base import Table


def build_tables(idx: Index) -> list[Table]:
    return [fn(idx) for fn in ALL_TABLES]


def write_report(inputs: list[Path], out_dir: Path, *, figures: bool = True, title: str = "adeptsim report",
                 log: Callable[[str], None] | None = None, wall_time_s: float | None = None,
                 progress: Callable[[float], None] | None = None) -> dict:
    """Write ``out_dir/REPORT.md``, ``out_dir/tables/table_X_Y.csv`` and ``out_dir/figures/*.png``;
    ``progress(fraction)`` follows the drawing of the figures."""
    t0 = time.monotonic()
    idx = build_index(inputs)
    tables = build_tables(idx)
    fig_paths: dict[str, str] = {}
    if figures:
        from .figures import draw_report_figures  # matplotlib only here

        fig_paths = draw_report_figures(idx, out_dir / "figures", log=log, progress=progress)
        fig_paths = {k: str(Path(v).relative_to(out_dir)) for k, v in fig_paths.items()}
    present = [t for t in tables if t.blocks]
    missing = [t for t in tables if not t.blocks]
    for t in present:
        write_atomic(out_dir / "tables" / f"table_{t.id.replace('.', '_')}.csv", table_csv(t))
    lines = [f"# {title}", "",
             f"adeptsim {__version__}; {len(idx.entries)} artefacts from {', '.join(map(str, inputs))}.",
             "Each cell: **ours / thesis (deviation)**. Thesis values come from "
             "`src/adeptsim/data/thesis_reference.yaml`; the known defects of the printed tables are in "
             "`docs/thesis_account.md` (the project's account of the thesis's errata and inferred inputs) "
             "and in that file's comments.", ""]
    if wall_time_s is not None:
        lines += [f"Computed in {wall_time_s:.0f} s of wall time.", ""]
    lines += ["## Verdicts", "", summary_md(present), ""]
    if missing:
        lines += ["Not computed (no matching artefacts): " + ", ".join(f"Table {t.id}" for t in missing), ""]
    lines += ["## Tables", ""]
    for t in present:
        lines += [table_md(t, figures=fig_paths), ""]
    shown = {f for t in present for f in t.figures}
    extra = sorted(set(fig_paths) - shown)
    if extra:
        lines += ["## Other figures", ""]
        for fid in extra:
            lines += [f"![{fid}]({fig_paths[fid]})", ""]
    from .fe_check import fe_check_section  # rendered when fecheck --replay artefacts are inputs

    lines += fe_check_section(idx, out_dir, figures=figures, log=log)
    from .shaping import shaping_section  # rendered when shaping artefacts are inputs

    lines += shaping_section(idx, out_dir, figures=figures, log=log)
    from .elastic_section import elastic_section  # rendered when motor-limited simulate artefacts are inputs

    lines += elastic_section(idx, out_dir, log=log)
    from .tracking_section import tracking_section  # rendered when track artefacts are inputs

    lines += tracking_section(idx, out_dir, log=log)
    write_atomic(out_dir / "REPORT.md", "\n".join(lines) + "\n")
    verdicts = {t.id: t.status for t in present}
    return {"report": str(out_dir / "REPORT.md"), "tables": verdicts, "missing_tables": [t.id for t in missing],
            "figures": sorted(fig_paths), "artefacts": len(idx.entries),
            "seconds": round(time.monotonic() - t0, 2)}


def dumps(summary: dict) -> str:
    return json.dumps(summary)
