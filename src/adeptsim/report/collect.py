"""Gather the ``--json`` metrics of many runs into one table (one row per artefact), so that a
shell loop over ``--set`` values ends in one CSV."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import yaml

from ..artifacts import read_artifact
from ..errors import ArtifactError
from .index import collect_artifacts, law_label, path_label

#: Case keys written in front of the metrics (what a sweep usually varies).
CASE_COLUMNS = ("name", "payload", "path.blend.type", "path.blend.d", "path.blend.e", "profile.law",
                "profile.accel_fraction", "profile.cycle_time", "robot.youngs_modulus", "simulation.damping_ratio")


def _dig(d: dict, dotted: str):
    for part in dotted.split("."):
        if not isinstance(d, dict) or part not in d:
            return None
        d = d[part]
    return d


def _flatten(prefix: str, value, out: dict) -> None:
    if isinstance(value, dict):
        for k, v in value.items():
            _flatten(f"{prefix}.{k}" if prefix else k, v, out)
    elif isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            _flatten(f"{prefix}_{i}", v, out)
    else:
        out[prefix] = value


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
    rows, columns = [], ["artefact", "stage", "case_hash", "path_label", "law_label"] + list(CASE_COLUMNS)
    for a in arts:
        case = yaml.safe_load(a.case_yaml)
        row = {"artefact": str(a.path), "stage": a.stage, "case_hash": a.case_hash,
               "path_label": path_label(case["path"]["blend"]), "law_label": law_label(case["profile"])}
        for key in CASE_COLUMNS:
            row[key] = _dig(case, key)
        metrics: dict = {}
        _flatten("", a.json, metrics)
        for k in metrics:
            if k not in columns:
                columns.append(k)
        row.update(metrics)
        rows.append(row)
    return columns, rows


def to_csv(columns: list[str], rows: list[dict]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=columns, lineterminator="\n", extrasaction="ignore")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in columns})
    return buf.getvalue()
