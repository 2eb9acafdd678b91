"""The search space of ``adeptsim optimize`` checked against the case schema: dotted case keys,
their kinds (a range of a number, choices of a literal) and the optional sections they lie in.

The schema is read from the pydantic models (``root``, the :class:`~adeptsim.spec.Case` model),
never hard-coded, so keys a newer schema adds are searchable as soon as they exist.  The
sampling of a trial is :mod:`adeptsim.study.optimize_space`.
"""

from __future__ import annotations

import types
import typing
from dataclasses import dataclass
from typing import Any, Literal

from pydantic import BaseModel

from .optimize import range_of

#: Keys that are not design variables.
_FORBIDDEN = ("name", "optimize")


@dataclass(frozen=True)
class Dimension:
    """One searched key: ``choices`` (a list) or a numeric range ``low..high`` (``integer``
    when the case field is an int)."""

    key: str
    choices: tuple | None = None
    low: float = 0.0
    high: float = 0.0
    log: bool = False
    integer: bool = False
    #: the optional section (e.g. ``profile.shaper``) that the choice ``none`` removes
    optional_section: str | None = None


def _models_in(annotation) -> list[type[BaseModel]]:
    """The pydantic models an annotation admits (``Model``, ``Model | None``, unions)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    out: list[type[BaseModel]] = []
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        for arg in typing.get_args(annotation):
            out.extend(_models_in(arg))
    elif typing.get_origin(annotation) is typing.Annotated:
        out.extend(_models_in(typing.get_args(annotation)[0]))
    return out


def _leaf_kind(annotation) -> tuple[str, tuple]:
    """('literal', values) | ('int', ()) | ('float', ()) | ('other', ()) of a leaf field."""
    origin = typing.get_origin(annotation)
    if origin is Literal:
        return "literal", typing.get_args(annotation)
    if origin is typing.Annotated:
        return _leaf_kind(typing.get_args(annotation)[0])
    if origin in (typing.Union, types.UnionType):
        kinds = [_leaf_kind(a) for a in typing.get_args(annotation) if a is not type(None)]
        lits = tuple(v for k, vals in kinds if k == "literal" for v in vals)
        if kinds and all(k == "literal" for k, _ in kinds):
            return "literal", lits
        if any(k == "float" for k, _ in kinds):
            return "float", ()
        if any(k == "int" for k, _ in kinds):
            return "int", ()
        return "other", ()
    if annotation is bool:
        return "other", ()
    if annotation is int:
        return "int", ()
    if annotation is float:
        return "float", ()
    return "other", ()


def resolve_key(key: str, root: type[BaseModel]):
    """The leaf field of the case schema that dotted ``key`` names; ``ValueError`` if none."""
    parts = key.split(".")
    if not all(parts):
        raise ValueError(f"space: '{key}' is not a dotted case key such as profile.cycle_time")
    if parts[0] in _FORBIDDEN:
        raise ValueError(f"space: '{key}' cannot be searched (not a design variable)")
    models: list[type[BaseModel]] = [root]
    for i, part in enumerate(parts):
        field = next((m.model_fields[part] for m in models if part in m.model_fields), None)
        if field is None:
            where = ".".join(parts[:i]) or "the case"
            allowed = sorted({f for m in models for f in m.model_fields if not (i == 0 and f in _FORBIDDEN)})
            raise ValueError(f"space: unknown key '{key}' ('{part}' is not a key of {where}; "
                             f"allowed: {', '.join(allowed)})")
        sub = _models_in(field.annotation)
        if i == len(parts) - 1:
            if sub and _leaf_kind(field.annotation)[0] == "other":
                raise ValueError(f"space: '{key}' is a section, not a value; search its keys "
                                 f"({', '.join(sorted({f for m in sub for f in m.model_fields}))})")
            return field
        if not sub:
            raise ValueError(f"space: unknown key '{key}' ('{'.'.join(parts[:i + 1])}' is a value, not a section)")
        models = sub
    raise AssertionError("unreachable")


def optional_parent(key: str, root: type[BaseModel]) -> str | None:
    """The dotted key of the nearest enclosing section of ``key`` that may be absent (its
    default is None, like ``profile.shaper``), or None."""
    parts = key.split(".")
    models: list[type[BaseModel]] = [root]
    found = None
    for i, part in enumerate(parts[:-1]):
        field = next((m.model_fields[part] for m in models if part in m.model_fields), None)
        if field is None:
            return None
        if field.default is None and not field.is_required():
            found = ".".join(parts[: i + 1])
        models = _models_in(field.annotation)
    return found


def check_space(space: dict[str, Any], root: type[BaseModel]) -> list[Dimension]:
    """Validate ``space`` against the case schema; return its dimensions (``ValueError`` with a
    one-line message otherwise).  A range's ends and the numeric choices must lie within the
    bounds the schema gives the key (:func:`field_bounds`: a cycle time > 0, a damping ratio
    in [0, 1), ...), read from the field itself, so every key is covered."""
    dims = []
    for key, dom in space.items():
        field = resolve_key(key, root)
        kind, values = _leaf_kind(field.annotation)
        if isinstance(dom, list):
            parent = optional_parent(key, root)
            if kind == "literal":
                bad = [v for v in dom if v not in values and not (parent and v in (None, "none"))]
                if bad:
                    raise ValueError(f"space.{key}: {bad[0]!r} is not allowed; allowed: "
                                     f"{', '.join(map(str, values))}")
            bounds = field_bounds(field)
            for v in dom:
                msg = bounds_error(key, v, bounds, "choice")
                if msg:
                    raise ValueError(f"space.{key}: {msg}")
            dims.append(Dimension(key, choices=tuple(dom), optional_section=parent))
        else:
            if kind not in ("float", "int"):
                raise ValueError(f"space.{key}: a range needs a numeric key; give a list of choices"
                                 + (f" from {', '.join(map(str, values))}" if values else ""))
            r = range_of(dom)
            bounds = field_bounds(field)  # every value of the range is one the case takes
            for end, v in (("low", r.low), ("high", r.high)):
                msg = bounds_error(key, v, bounds, end)
                if msg:
                    raise ValueError(f"space.{key}: {msg}")
            dims.append(Dimension(key, low=r.low, high=r.high, log=r.log, integer=kind == "int"))
    return dims


# ---- the schema's bounds of a searched or swept key ------------------------------------------


def _constraints_in(annotation) -> list:
    """The numeric constraints (annotated_types Gt/Ge/Lt/Le) inside an annotation's
    ``Annotated[...]`` parts (``Annotated[float, Field(gt=0)] | None`` and the like)."""
    out: list = []
    origin = typing.get_origin(annotation)
    if origin is typing.Annotated:
        base, *meta = typing.get_args(annotation)
        for m in meta:
            out.extend(m.metadata if hasattr(m, "metadata") else [m])
        out.extend(_constraints_in(base))
    elif origin in (typing.Union, types.UnionType):
        for arg in typing.get_args(annotation):
            out.extend(_constraints_in(arg))
    return out


def field_bounds(field) -> list[tuple[str, float]]:
    """The bounds the case schema puts on a numeric field: ``[(op, value)]`` with op one of
    ``>``, ``>=``, ``<``, ``<=`` (pydantic ``Field(gt=.., ge=.., lt=.., le=..)``), read from
    the field and from the numeric members of its annotation."""
    ops = (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<="))
    out = []
    for c in [*field.metadata, *_constraints_in(field.annotation)]:
        for attr, op in ops:
            v = getattr(c, attr, None)
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                out.append((op, float(v)))
    return out


def _ok(value: float, op: str, bound: float) -> bool:
    return {">": value > bound, ">=": value >= bound, "<": value < bound, "<=": value <= bound}[op]


def describe_bounds(bounds: list[tuple[str, float]]) -> str:
    return " and ".join(f"{op} {b:g}" for op, b in bounds)


def bounds_error(key: str, value: Any, bounds: list[tuple[str, float]], what: str = "") -> str | None:
    """The message for a number ``value`` of ``key`` outside ``bounds`` (None if inside, or
    not a number)."""
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        return None
    bad = [(op, b) for op, b in bounds if not _ok(float(value), op, b)]
    if not bad:
        return None
    return f"{what or 'value'} {value:g} is outside the range of {key}; allowed: {describe_bounds(bounds)}"


def leaf_field(key: str, root: type[BaseModel]):
    """The schema field that dotted ``key`` names, or None (a section, an unknown key)."""
    models: list[type[BaseModel]] = [root]
    field = None
    for part in key.split("."):
        field = next((m.model_fields[part] for m in models if part in m.model_fields), None)
        if field is None:
            return None
        models = _models_in(field.annotation)
    return field
