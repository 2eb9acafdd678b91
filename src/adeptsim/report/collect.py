"""Gather the ``--json`` metrics of many runs into one table (one row per artefact), so that a
shell loop over ``--set`` values (or a sweep) ends in one CSV.

Columns: the artefact, its stage and case name; then every case key (flattened, dotted) whose
value differs between the collected artefacts, so that rows that differ only by an override
say which; then the stage's options that are part of the artefact's identity
(``formulation``, ``direct``, ``mode``, ``payload`` ...); then the labels and hashes; then
the metrics.  Rows are sorted by case name, then by the differing keys and options, so that
the same artefacts give the same table.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path


from ..artifacts import case_data, read_artifact
from ..errors import ArtifactError
from .index import collect_artifacts, law_label, path_label


def _flatten(prefix: str, value, out: dict) -> None:
    """Metrics: nested dicts as dotted keys, lists as ``key_0, key_1, ...``."""
    if isinstance(value, dict):
        for k, v in value.items():
            _flatten(f"{prefix}.{k}" if prefix else k, v, out)
    elif isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            _flatten(f"{prefix}_{i}", v, out)
    else:
        out[prefix] = value


def flat_case(case: dict, prefix: str = "") -> dict:
    """Case keys as dotted names; a list value (a point, a vector) stays one value, as JSON."""
    out: dict = {}
    for k, v in case.items():
        key = f"{prefix}.{k}" if prefix else str(k)
        if isinstance(v, dict):
            out.update(flat_case(v, key))
        else:
            out[key] = json.dumps(v) if isinstance(v, (list, tuple)) else v
    return out


def _order(v):
    """Sort key of a cell: missing first, then numbers by value, then text."""
    if v is None or v == "":
        return (0, 0.0, "")
    if isinstance(v, bool):
        return (1, float(v), "")
    if isinstance(v, (int, float)):
        return (1, float(v), "")
    return (2, 0.0, str(v))


def _cell(v):
    return json.dumps(v) if isinstance(v, (list, tuple, dict)) else v


def collect_rows(inputs: list[Path], stage: str | None = None) -> tuple[list[str], list[dict]]:
    """Rows (dicts) and the ordered column names; refuses a mix of stages unless ``stage``."""
    files = collect_artifacts(inputs)
    arts = [read_artifact(f) for f in files]
    if stage is not None:
        arts = [a for a in arts if a.stage == stage]
        if not arts:
            raise ArtifactError(f"no '{stage}' artefacts among {len(files)} files")
    stages = sorted({a.stage for a in arts})
    if len(stages) > 1:
        counts = ", ".join(f"{s}: {sum(a.stage == s for a in arts)}" for s in stages)
        raise ArtifactError(f"a mix of stages ({counts}); choose one with --stage")
    cases = [case_data(a.case_yaml) for a in arts]
    flats = [flat_case(c) for c in cases]
    keys = sorted({k for f in flats for k in f} - {"name"})
    differing = [k for k in keys if len({json.dumps(f.get(k), sort_keys=True) for f in flats}) > 1]
    opt_keys = sorted({k for a in arts for k in a.options})
    rows = []
    for a, case, flat in zip(arts, cases, flats):
        row = {"artefact": str(a.path), "stage": a.stage, "name": case.get("name")}
        row.update({k: flat.get(k) for k in differing})
        row.update({f"option.{k}": _cell(a.options.get(k)) for k in opt_keys})
        blend, prof = (case.get("path") or {}).get("blend"), case.get("profile")
        row.update({"path_label": path_label(blend) if blend else None,
                    "law_label": law_label(prof) if prof else None,
                    "case_hash": a.case_hash, "identity": a.identity})
        metrics: dict = {}
        _flatten("", a.json, metrics)
        row.update({k: v for k, v in metrics.items() if k not in row})
        rows.append(row)
    columns = ["artefact", "stage", "name", *differing, *(f"option.{k}" for k in opt_keys),
               "path_label", "law_label", "case_hash", "identity"]
    for r in rows:
        columns += [k for k in r if k not in columns]
    sort_cols = ["name", *differing, *(f"option.{k}" for k in opt_keys), "artefact"]
    rows.sort(key=lambda r: tuple(_order(r.get(k)) for k in sort_cols))
    return columns, rows


def to_csv(columns: list[str], rows: list[dict]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=columns, lineterminator="\n", extrasaction="ignore")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in columns})
    return buf.getvalue()
