"""The in-process API: evaluate a case (or many) the way a stage command does, without a shell.

>>> from adeptsim.study.evaluate import evaluate
>>> m = evaluate("cases/thesis/set1.yaml", overrides=["simulation.damping_ratio=0.02"])  # doctest: +SKIP
>>> m["max_deflection_m"]  # doctest: +SKIP

:func:`evaluate` returns the dict the stage's ``--json`` prints (non-finite -> ``None``); with
``write=True`` the artefacts go to their usual place under ``out_root`` (the case folder and
the store, ``docs/artifacts.md``) and the dict has one more key, ``"artifact"``.  Bad input
raises :class:`adeptsim.errors.AdeptError` subclasses (:class:`~adeptsim.errors.InputError`
names the field); nothing is printed, nothing exits.

Results that other stages read (path, profile, ik, and whatever a registered stage reads)
are kept in an in-memory cache keyed by their identity, the hash of the inputs each stage
reads (:func:`adeptsim.pipeline.identity`), within :data:`CACHE_BYTES`, so that cases that
share a path and a law (other payloads, damping, stiffness) compute them once.
"""

from __future__ import annotations

import re
from collections import OrderedDict
from pathlib import Path
from typing import Any, Iterable

from pydantic import ValidationError

from .. import spec
from ..canonical import jsonable
from ..errors import AdeptError, InputError, os_error_message
from ..spec.loading import format_validation_error

__all__ = ["evaluate", "evaluate_many", "clear_cache", "resolve_case"]

#: Memory budget of the cache of results [bytes] (a set-2 simulation is about 10 MB).
CACHE_BYTES = 512 * 2**20


def _nbytes(art) -> int:
    return sum(getattr(v, "nbytes", 0) for v in art.datasets.values())


class _LRU(OrderedDict):
    """Identity -> artefact within ``max_bytes`` of arrays (least recently used dropped first)."""

    def __init__(self, max_bytes: int):
        super().__init__()
        self.max_bytes = max_bytes
        self.nbytes = 0

    def get(self, key, default=None):
        if key not in self:
            return default
        self.move_to_end(key)
        return super().__getitem__(key)

    def __setitem__(self, key, value):
        if key in self:
            self.nbytes -= _nbytes(super().__getitem__(key))
        super().__setitem__(key, value)
        self.nbytes += _nbytes(value)
        while self.nbytes > self.max_bytes and len(self) > 1:
            _, old = self.popitem(last=False)
            self.nbytes -= _nbytes(old)

    def clear(self):
        super().clear()
        self.nbytes = 0


_CACHE = _LRU(CACHE_BYTES)


def clear_cache() -> None:
    """Forget the upstream results kept in memory."""
    _CACHE.clear()


def _field_of(text: str, head: str) -> str:
    """The first field a one-line message of ``spec`` names after its source ``head``
    (``HEAD[ (--set ...)]: FIELD: what is wrong``), or ""."""
    if not text.startswith(head):
        return ""
    m = re.match(r"^(?: \(.*?\))?: (--?[A-Za-z][\w-]*|[A-Za-z_][\w.\[\]]*): ", text[len(head):])
    return m.group(1) if m else ""


def _validate(data: dict, source: str, overrides: list[str]):
    """``spec.Case`` of ``data``; an :class:`InputError` whose ``.field`` is the first field at fault."""
    try:
        return spec.Case.model_validate(data)
    except ValidationError as exc:
        loc = ".".join(str(p) for p in exc.errors()[0]["loc"])
        msg = format_validation_error(source, overrides, exc)
        err = InputError("", msg)
        err.field = _field_of(msg, source) or loc
        raise err from None


def _load(path: str | Path, overrides: list[str]):
    """``spec.load_case`` with the field at fault in ``.field`` of its :class:`InputError`."""
    try:
        return spec.load_case(path, overrides)
    except InputError as exc:
        if not exc.field:
            exc.field = _field_of(str(exc), str(Path(path)))
        raise


def resolve_case(case: Any, overrides: list[str] | None = None):
    """``(case, base)``: the validated case with ``overrides`` applied, and the case without them
    (``base`` decides the case folder: equal to it -> ``<name>``, else ``<name>-<hash>``)."""
    overrides = list(overrides or [])
    if isinstance(overrides, str) or not all(isinstance(o, str) for o in overrides):
        raise InputError("overrides", "a list of 'dotted.key=value' strings, like --set")
    if isinstance(case, spec.Case):
        base = case
        if not overrides:
            return case, base
        return _validate(spec.apply_overrides(case.model_dump(mode="json"), overrides),
                         f"case '{case.name}'", overrides), base
    if isinstance(case, (str, Path)):
        c = _load(case, overrides)
        return c, (_load(case, []) if overrides else c)
    if isinstance(case, dict):
        base = _validate(case, "case data", [])
        if not overrides:
            return base, base
        return _validate(spec.apply_overrides(case, overrides), "case data", overrides), base
    raise InputError("case", f"a spec.Case, a YAML path or a dict of case data, got {type(case).__name__}")


def _evaluate(case: Any, overrides, stage: str, options, write: bool, out_root) -> dict:
    from .. import pipeline, store  # the stages and h5py: imported when a case runs (a light import)
    from ..stages.registry import stage_options

    c, base = resolve_case(case, overrides)
    st, opts = stage_options(stage, options)
    pipeline.identity(st, c, opts)  # checks the options before anything runs
    if not write:
        ctx = store.Context(write=False, cache=_CACHE)
        art = store.obtain(st, c, ctx, opts)
        return jsonable(art.json)
    root = Path(out_root)
    folder = pipeline.case_folder(c, root, base)
    try:
        art = store.run_stage(st, c, root=root, folder=folder, options=opts, cache=_CACHE,
                              read_back=False)
    except OSError as exc:  # a folder that cannot be written, a full disk: a typed error
        from .runguard import WriteFailed

        raise WriteFailed(f"cannot write the artefact: {os_error_message(exc, root)}") from None
    return {**jsonable(art.json), "artifact": str(art.path)}


def evaluate(case: Any, *, overrides: list[str] | None = None, stage: str = "simulate",
             options: dict | None = None, write: bool = False, out_root: str | Path = "outputs") -> dict:
    """Run ``stage`` for ``case`` in this process and return its ``--json`` dict.

    Parameters
    ----------
    case : a :class:`adeptsim.spec.Case`, a YAML path (str or Path) or a dict of case data.
    overrides : ``["dotted.key=value", ...]``, exactly like ``--set``.
    stage : any stage (``path``, ``profile``, ``ik``, ``modal``, ``simulate``, ...).
    options : the stage's options as its command has them, by their Python names: the
        keyword-only parameters of the stage's ``run`` (:func:`adeptsim.stages.registry.options_of`),
        e.g. simulate ``{"nonlinear", "direct", "torques"}``; modal ``{"points": [[x, y]],
        "payload", "load": [fx, fy], "grid", "along", "n_modes"}``; ik ``{"workspace"}``
        (the ``workspace`` stage, ``{"grid"}``).
    write : also write the artefacts (case folder under ``out_root`` and the store); the dict
        then has the key ``"artifact"`` (the path shown in the case folder, a hard link to the
        stored file: cases with the same inputs to a stage share its bytes).

    Raises :class:`adeptsim.errors.AdeptError` (e.g. :class:`~adeptsim.errors.InputError` with
    ``.field``) on bad input; never prints or exits."""
    return _evaluate(case, overrides, stage, options, write, out_root)


def evaluate_many(cases: Iterable[Any], *, stage: str = "simulate", options: dict | None = None,
                  write: bool = False, out_root: str | Path = "outputs", errors: str = "raise") -> list:
    """:func:`evaluate` over ``cases`` (each a case as :func:`evaluate` takes it, or a pair
    ``(case, overrides)``), in order, sharing the upstream results of cases with equal inputs
    to path, profile and ik.  ``errors="return"``: a failed case's entry is its exception
    (an :class:`~adeptsim.errors.AdeptError`) and the others still run."""
    if errors not in ("raise", "return"):
        raise InputError("errors", f"'{errors}' is not allowed; allowed: raise, return")
    out: list = []
    for item in cases:
        case, overrides = item if isinstance(item, tuple) else (item, None)
        try:
            out.append(_evaluate(case, overrides, stage, options, write, out_root))
        except AdeptError as exc:
            if errors == "raise":
                raise
            out.append(exc)
    return out
