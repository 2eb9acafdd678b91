"""The sweep file: a base case and its variations, expanded into a list of cases.

A sweep file (YAML) holds

- ``base: CASE.yaml`` (a case file) or ``case: {...}`` (the case inline);
- ``stage``: the stage whose metrics the table holds (default ``simulate``) and ``options``:
  that stage's options as the in-process API takes them (e.g. ``{nonlinear: true}``);
- the variations: ``grid`` (the product of its lists), ``zip`` (lists of equal length taken
  together), ``random`` (``n`` cases drawn with ``seed`` from ``space``: ``{low, high}``
  uniform, ``{low, high, log: true}`` log-uniform, ``{choices: [...]}``) or ``overrides_csv``
  (one case a row, a dotted case key a column, each cell parsed as YAML, an empty cell leaves
  the key at its base value); any one of them, or ``grid`` with ``zip`` (every grid point with
  every zip row).

A key is a dotted case key exactly as ``--set`` takes it; it must name a field of the case
schema.  Relative paths (``base``, ``overrides_csv``) are looked up next to the sweep file
first, then in the current folder.  Nothing here runs a case: :func:`load_sweep` only reads,
checks and expands, and raises :class:`~adeptsim.errors.InputError` naming the file and the
field on bad input.
"""

from __future__ import annotations

import csv
import itertools
import json
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import yaml

from ..canonical import digest
from ..errors import InputError
from .case import Case

TOP_KEYS = ("base", "case", "stage", "options", "grid", "zip", "random", "overrides_csv")
#: The allowed combinations of variation sections.
COMBINATIONS = ({"grid"}, {"zip"}, {"random"}, {"overrides_csv"}, {"grid", "zip"})
MAX_CASES = 1_000_000


@dataclass(frozen=True)
class SweepCase:
    """One case of a sweep: its position, the swept values and the ``--set`` overrides."""

    index: int
    keys: dict[str, Any]
    overrides: tuple[str, ...]

    def case_id(self, base_data: dict, stage: str, options: dict) -> str:
        """Hash of everything that makes this case's result: base data, overrides, stage, options."""
        return digest([base_data, sorted(self.overrides), stage, options])


@dataclass
class Sweep:
    source: Path
    stage: str
    options: dict[str, Any]
    base_data: dict[str, Any]
    base_label: str
    key_names: list[str]
    cases: list[SweepCase] = field(default_factory=list)

    @property
    def name(self) -> str:
        return self.source.stem


def _err(src: Path, fieldname: str, msg: str) -> InputError:
    return InputError("", f"{src}: {fieldname}: {msg}")


def _resolve(src: Path, rel: str, fieldname: str) -> Path:
    p = Path(rel).expanduser()
    candidates = [p] if p.is_absolute() else [src.parent / p, Path.cwd() / p]
    for c in candidates:
        if c.is_file():
            return c.resolve()
    where = " or ".join(str(c) for c in candidates)
    raise _err(src, fieldname, f"file not found (looked for {where})")


def _model_of(annotation: Any):
    """The pydantic model class inside an annotation (``X``, ``X | None``, ``Optional[X]``), or None."""
    from pydantic import BaseModel

    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        for arg in typing.get_args(annotation):
            m = _model_of(arg)
            if m is not None:
                return m
    return None


def check_key(key: str) -> None:
    """Raise ``ValueError`` unless ``key`` (dotted) names a field of the case schema."""
    model: Any = Case
    parts = key.split(".")
    if not all(parts):
        raise ValueError(f"'{key}' is not a dotted case key such as profile.cycle_time")
    for i, part in enumerate(parts):
        if model is None:
            raise ValueError(f"'{'.'.join(parts[:i])}' is a value, not a section; '{key}' is not a case key")
        fields = model.model_fields
        if part not in fields:
            allowed = ", ".join(fields)
            where = ".".join(parts[:i]) or "the case"
            raise ValueError(f"unknown key '{part}' in {where} (allowed: {allowed})")
        model = _model_of(fields[part].annotation)


def _value_text(v: Any) -> str:
    """A value as ``--set`` parses it (JSON is YAML)."""
    return json.dumps(v)


def _mapping(src: Path, data: Any, fieldname: str) -> dict:
    if not isinstance(data, dict) or not data:
        raise _err(src, fieldname, "must be a non-empty mapping of dotted case keys to values")
    for k in data:
        if not isinstance(k, str):
            raise _err(src, fieldname, f"key {k!r} is not a dotted case key")
        try:
            check_key(k)
        except ValueError as exc:
            raise _err(src, f"{fieldname}.{k}", str(exc)) from None
    return data


def check_values(src: Path, fieldname: str, key: str, values: list, what: str = "value") -> None:
    """Refuse a number of ``values`` outside the bounds the case schema gives ``key``
    (:func:`adeptsim.spec.space.field_bounds`): every case of the sweep would fail with it."""
    from .space import bounds_error, field_bounds, leaf_field

    field = leaf_field(key, Case)
    if field is None:
        return
    bounds = field_bounds(field)
    for v in values:
        msg = bounds_error(key, v, bounds, what)
        if msg:
            raise _err(src, fieldname, msg)


def _lists(src: Path, data: Any, fieldname: str) -> dict[str, list]:
    data = _mapping(src, data, fieldname)
    for k, v in data.items():
        if not isinstance(v, list) or not v:
            raise _err(src, f"{fieldname}.{k}", f"must be a non-empty list of values, got {v!r}")
        check_values(src, f"{fieldname}.{k}", k, v)
    return data


def _random(src: Path, data: Any) -> tuple[list[str], list[list]]:
    import numpy as np

    if not isinstance(data, dict):
        raise _err(src, "random", "must be a mapping {n, seed, space}")
    extra = set(data) - {"n", "seed", "space"}
    if extra:
        raise _err(src, f"random.{sorted(extra)[0]}", "unknown key; allowed: n, seed, space")
    n, seed = data.get("n"), data.get("seed", 0)
    if not isinstance(n, int) or isinstance(n, bool) or not 1 <= n <= MAX_CASES:
        raise _err(src, "random.n", f"must be an integer in [1, {MAX_CASES}], got {n!r}")
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise _err(src, "random.seed", f"must be a non-negative integer, got {seed!r}")
    space = _mapping(src, data.get("space"), "random.space")
    rng = np.random.default_rng(seed)
    columns: list[list] = []
    for k, spec in space.items():
        f = f"random.space.{k}"
        if not isinstance(spec, dict):
            raise _err(src, f, "must be {low, high} (optionally log: true) or {choices: [...]}")
        if set(spec) == {"choices"}:
            ch = spec["choices"]
            if not isinstance(ch, list) or not ch:
                raise _err(src, f"{f}.choices", "must be a non-empty list")
            check_values(src, f"{f}.choices", k, ch, "choice")
            columns.append([ch[i] for i in rng.integers(0, len(ch), size=n)])
            continue
        if not {"low", "high"} <= set(spec) or set(spec) - {"low", "high", "log"}:
            raise _err(src, f, f"allowed: {{low, high}}, {{low, high, log: true}} or {{choices: [...]}}, got {spec}")
        lo, hi, log = spec["low"], spec["high"], bool(spec.get("log", False))
        ok = all(isinstance(x, (int, float)) and not isinstance(x, bool) and np.isfinite(x) for x in (lo, hi))
        if not ok or not lo < hi or (log and lo <= 0):
            raise _err(src, f, f"needs finite numbers low < high{' (> 0 with log)' if log else ''}, got low={lo!r}, high={hi!r}")
        check_values(src, f"{f}.low", k, [lo], "low")
        check_values(src, f"{f}.high", k, [hi], "high")
        u = rng.random(n)
        vals = np.exp(np.log(lo) + u * (np.log(hi) - np.log(lo))) if log else lo + u * (hi - lo)
        columns.append([float(x) for x in vals])
    return list(space), [list(row) for row in zip(*columns)]


def _csv_rows(src: Path, rel: Any) -> tuple[list[str], list[list]]:
    if not isinstance(rel, str):
        raise _err(src, "overrides_csv", f"must be a file name, got {rel!r}")
    path = _resolve(src, rel, "overrides_csv")
    try:
        with path.open(newline="") as fh:
            rows = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise _err(src, "overrides_csv", f"{path}: cannot read ({exc.__class__.__name__})") from None
    rows = [r for r in rows if any(c.strip() for c in r)]
    if len(rows) < 2:
        raise _err(src, "overrides_csv", f"{path}: needs a header of dotted case keys and at least one row")
    header = [h.strip() for h in rows[0]]
    for h in header:
        try:
            check_key(h)
        except ValueError as exc:
            raise _err(src, "overrides_csv", f"{path}: column '{h}': {exc}") from None
    if len(set(header)) != len(header):
        raise _err(src, "overrides_csv", f"{path}: a column appears twice")
    values = []
    for i, r in enumerate(rows[1:], start=2):
        if len(r) != len(header):
            raise _err(src, "overrides_csv", f"{path}: line {i} has {len(r)} cells, the header {len(header)}")
        row = []
        for h, cell in zip(header, r):
            try:
                row.append(None if not cell.strip() else yaml.safe_load(cell))
            except yaml.YAMLError:
                raise _err(src, "overrides_csv", f"{path}: line {i}, column '{h}': '{cell}' is not valid YAML") from None
        values.append(row)
    for j, h in enumerate(header):
        check_values(src, f"overrides_csv ({path}, column '{h}')", h, [r[j] for r in values if r[j] is not None])
    return header, values


def _base(src: Path, data: dict) -> tuple[dict, str]:
    if ("base" in data) == ("case" in data):
        raise _err(src, "base", "give exactly one of 'base' (a case file) and 'case' (the case inline)")
    if "case" in data:
        if not isinstance(data["case"], dict):
            raise _err(src, "case", "must be a mapping (the case inline)")
        return data["case"], f"{src} (inline case)"
    if not isinstance(data["base"], str):
        raise _err(src, "base", f"must be a case file name, got {data['base']!r}")
    path = _resolve(src, data["base"], "base")
    try:
        base = yaml.safe_load(path.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise _err(src, "base", f"{path}: cannot read the case file ({exc.__class__.__name__})") from None
    if not isinstance(base, dict):
        raise _err(src, "base", f"{path}: a case file must be a YAML mapping")
    return base, str(path)


def load_sweep(path: str | Path, check_stage: Callable[[str, dict], Any] | None = None) -> Sweep:
    """Read, check and expand a sweep file (no case is run).  Raises :class:`InputError`.

    ``check_stage(stage, options)`` checks the stage and its options against the stages that
    exist (:func:`adeptsim.study.sweep.read_sweep` passes the stage registry's); it raises an
    :class:`InputError` whose field is ``stage`` or ``options``."""
    src = Path(path)
    try:
        data = yaml.safe_load(src.read_text())
    except FileNotFoundError:
        raise InputError("", f"{src}: sweep file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError("", f"{src}: cannot read the sweep file ({exc.__class__.__name__})") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark else ""
        raise InputError("", f"{src}: malformed YAML{where}") from None
    if not isinstance(data, dict):
        raise InputError("", f"{src}: a sweep file must be a YAML mapping with base/case, stage and grid/zip/random/overrides_csv")
    for k in data:
        if k not in TOP_KEYS:
            raise _err(src, str(k), f"unknown key; allowed: {', '.join(TOP_KEYS)}")
    base_data, base_label = _base(src, data)

    stage = data.get("stage", "simulate")
    options = data.get("options") or {}
    if not isinstance(options, dict):
        raise _err(src, "options", "must be a mapping of the stage's options")
    if check_stage is not None:
        try:
            check_stage(stage, options)
        except InputError as exc:
            raise _err(src, "stage" if exc.field == "stage" else "options", exc.message) from None

    present = {k for k in ("grid", "zip", "random", "overrides_csv") if k in data}
    if present not in COMBINATIONS:
        got = ", ".join(sorted(present)) or "none"
        raise _err(src, "grid", f"give one of grid, zip, random, overrides_csv, or grid with zip (got: {got})")

    names: list[str] = []
    rows: list[list] = [[]]
    if "grid" in data:
        grid = _lists(src, data["grid"], "grid")
        names += list(grid)
        rows = [list(p) for p in itertools.product(*grid.values())]
    if "zip" in data:
        z = _lists(src, data["zip"], "zip")
        lengths = {k: len(v) for k, v in z.items()}
        if len(set(lengths.values())) > 1:
            desc = ", ".join(f"{k}: {n}" for k, n in lengths.items())
            raise _err(src, "zip", f"lists must have equal lengths, got {desc}")
        dup = set(names) & set(z)
        if dup:
            raise _err(src, f"zip.{sorted(dup)[0]}", "is also a grid key; sweep a key in one place only")
        names += list(z)
        zrows = [list(r) for r in zip(*z.values())]
        rows = [g + zr for g in rows for zr in zrows]
    if "random" in data:
        names, rows = _random(src, data["random"])
    if "overrides_csv" in data:
        names, rows = _csv_rows(src, data["overrides_csv"])
    if len(rows) > MAX_CASES:
        raise _err(src, "grid", f"{len(rows)} cases; at most {MAX_CASES} in one sweep")

    cases = []
    for i, row in enumerate(rows):
        keys = dict(zip(names, row))
        ov = tuple(f"{k}={_value_text(v)}" for k, v in keys.items() if v is not None)
        cases.append(SweepCase(i, keys, ov))
    return Sweep(src, stage, options, base_data, base_label, names, cases)
