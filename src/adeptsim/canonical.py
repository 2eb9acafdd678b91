"""Canonical JSON: plain values, one text for equal values, and its digest.

The identity of an artefact, a study's problem, a sweep row and an override set is the
SHA-256 of the canonical JSON text of what it depends on (:func:`digest`): numpy values made
plain (:func:`jsonable`), keys sorted, no spaces.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["jsonable", "canonical_json", "digest", "file_digest"]


def jsonable(obj: Any) -> Any:
    """``obj`` with numpy scalars/arrays made plain and non-finite floats made ``None``, so that
    ``--json`` output is strict JSON (no ``NaN``/``Infinity``) that any parser reads."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if np.isfinite(v) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def canonical_json(obj: Any) -> str:
    """The one JSON text of ``obj``: plain values, sorted keys, no spaces (other objects, such
    as paths, by their ``str``)."""
    return json.dumps(jsonable(obj), sort_keys=True, separators=(",", ":"), default=str)


def digest(obj: Any, length: int = 16) -> str:
    """SHA-256 (hex, ``length`` characters) of :func:`canonical_json` of ``obj``."""
    return hashlib.sha256(canonical_json(obj).encode()).hexdigest()[:length]


def file_digest(path: str | Path, length: int = 64) -> str:
    """SHA-256 (hex, ``length`` characters) of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()[:length]
