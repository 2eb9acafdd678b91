"""Reading a case: the YAML text (a key given twice refused), the ``--set`` overrides, and the
one-line messages that name the file, every field at fault and the ``--set`` that gave it.

The schema itself is :mod:`adeptsim.spec.case`; both are the package :mod:`adeptsim.spec`.
"""

from __future__ import annotations

import copy
import json
import re
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from ..canonical import digest
from ..errors import InputError
from .case import Case



class DuplicateKeyError(yaml.constructor.ConstructorError):
    """A mapping of the YAML text names one key twice (the second would silently win)."""


class _CaseLoader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):
    """PyYAML's safe loader (libyaml's parser where PyYAML has it: the same nodes and marks,
    many times faster) that refuses a key given twice in one mapping."""

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen: dict = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=deep)
                try:
                    first = seen.get(key)
                except TypeError:  # an unhashable key: the base class reports it
                    continue
                line = key_node.start_mark.line + 1
                if first is not None:
                    where = f"line {line}" if first == line else f"lines {first} and {line}"
                    raise DuplicateKeyError(None, None, f"duplicate key '{key}' ({where}); give each key once",
                                            key_node.start_mark)
                seen[key] = line
        return super().construct_mapping(node, deep=deep)


def _yaml_load(text: str) -> Any:
    return yaml.load(text, Loader=_CaseLoader)  # noqa: S506 (a SafeLoader subclass)


def parse_override(text: str) -> tuple[list[str], Any]:
    """Parse ``dotted.key=value`` (value as YAML) into (keys, value)."""
    if "=" not in text:
        raise InputError("--set", f"'{text}' is not of the form dotted.key=value")
    key, raw = text.split("=", 1)
    keys = key.strip().split(".")
    if not all(keys):
        raise InputError("--set", f"'{key}' is not a dotted key such as profile.cycle_time")
    try:
        value = _yaml_load(raw)
    except DuplicateKeyError as exc:
        raise InputError(f"--set {key}", f"value '{raw}': {exc.problem}") from None
    except yaml.YAMLError as exc:
        raise InputError(f"--set {key}", f"value '{raw}' is not valid YAML ({exc.__class__.__name__})") from None
    return keys, value


def apply_overrides(data: dict, overrides: list[str]) -> dict:
    """Return a deep copy of ``data`` with every ``--set`` override applied (the input is not changed)."""
    out = copy.deepcopy(data)
    for text in overrides:
        keys, value = parse_override(text)
        node = out
        for i, k in enumerate(keys[:-1]):
            nxt = node.get(k)
            if nxt is None:
                nxt = node[k] = {}
            if not isinstance(nxt, dict):
                raise InputError(".".join(keys[: i + 1]), f"is a value, not a section; cannot set '{'.'.join(keys)}'")
            node = nxt
        node[keys[-1]] = value
    return out


def override_tag(overrides: list[str]) -> str:
    """Short stable hash of the overrides (order-insensitive for distinct keys), for output folders."""
    parsed = sorted((".".join(k), json.dumps(v, sort_keys=True, default=str)) for k, v in map(parse_override, overrides))
    return digest(parsed, 8)


def _override_key(text: str) -> str:
    return text.split("=", 1)[0].strip()


def overrides_behind(overrides: list[str], field: str, message: str = "") -> list[str]:
    """The ``--set`` overrides that gave the value of ``field`` (a dotted case key, ``""`` for
    the whole case) or of a key named in ``message`` (a check across fields names them)."""
    out = []
    for text in overrides:
        key = _override_key(text)
        if field and (field == key or field.startswith(key + ".")):
            out.append(text)
            continue
        tail = key[len(field) + 1:] if field and key.startswith(field + ".") else (key if not field else "")
        named = (tail and re.search(rf"(?<![\w.]){re.escape(tail)}(?!\w)", message)
                 or re.search(rf"(?<![\w.]){re.escape(key)}(?![\w.])", message))
        if named:
            out.append(text)
    return out


def describe_source(path: str | Path, overrides: list[str] | None, field: str = "", message: str = "") -> str:
    """``cases/x.yaml`` or, when the value at fault came from ``--set``, ``cases/x.yaml (--set payload=1e30)``."""
    behind = overrides_behind(list(overrides or []), field, message)
    return f"{path}" + (f" ({', '.join('--set ' + t for t in behind)})" if behind else "")


_UNION_TAGS = ("function-after", "function-before", "literal", "float", "int", "none", "str", "tuple")


_BOUND_ERRORS = ("greater_than", "greater_than_equal", "less_than", "less_than_equal")


def _unit_of(loc: tuple) -> str:
    """The unit ``[...]`` that the schema's description of field ``loc`` states, or ``""``."""
    from pydantic import BaseModel

    model, info = Case, None
    for part in loc:
        if not isinstance(part, str):
            continue  # an index into a tuple field
        fields = getattr(model, "model_fields", None)
        if not fields or part not in fields:
            break
        info = fields[part]
        subs = [a for a in (info.annotation, *getattr(info.annotation, "__args__", ()))
                if isinstance(a, type) and issubclass(a, BaseModel)]
        model = subs[0] if subs else None
    m = re.search(r"\[([^\]]+)\]", (info.description or "") if info is not None else "")
    return m.group(1) if m and m.group(1) != "1" else ""


def _shown(value: Any) -> str:
    """A value as the user wrote it (YAML 1.1 reads ``1e30`` as text, which pydantic converts)."""
    if isinstance(value, str):
        try:
            float(value)
            return value
        except ValueError:
            pass
    got = repr(value)
    return got if len(got) <= 60 else got[:57] + "..."


def format_validation_error(path: str | Path, overrides: list[str], exc: ValidationError) -> str:
    """One line listing every error (one per field), each with its dotted field."""
    parts: dict[str, str] = {}
    behind: list[str] = []
    for err in exc.errors():
        loc = ".".join(str(p) for p in err["loc"]
                       if not (isinstance(p, str) and p.split("[")[0] in _UNION_TAGS and p != err["loc"][0]))
        if loc in parts:  # a union reports each branch; keep the first
            continue
        msg = err["msg"]
        if msg.startswith("Value error, "):
            msg = msg[len("Value error, "):]
        if err["type"] == "extra_forbidden":
            msg = "unknown key (see `adeptsim schema` for the allowed keys)"
        elif ("input" in err and not isinstance(err["input"], (dict, list))
              and err["type"] not in ("missing", "value_error")):  # a value error states the value itself
            unit = _unit_of(err["loc"]) if err["type"] in _BOUND_ERRORS else ""
            msg = f"{msg}{' ' + unit if unit else ''} (got {_shown(err['input'])})"
        parts[loc] = f"{loc}: {msg}" if loc else msg
        behind += [t for t in overrides_behind(overrides, loc, msg) if t not in behind]
    source = f"{path}" + (f" ({', '.join('--set ' + t for t in behind)})" if behind else "")
    return f"{source}: " + "; ".join(parts.values())


def load_case(path: str | Path, overrides: list[str] | None = None) -> Case:
    """Read, override and validate a case file.  Raises :class:`InputError` with a one-line message."""
    path = Path(path)
    overrides = overrides or []
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise InputError("", f"{path}: case file not found") from None
    except IsADirectoryError:
        raise InputError("", f"{path}: is a folder; give a case file (YAML)") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError("", f"{path}: cannot read case file ({exc.__class__.__name__})") from None
    try:
        data = _yaml_load(text)
    except DuplicateKeyError as exc:
        raise InputError("", f"{path}: {exc.problem}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or "syntax error"
        raise InputError("", f"{path}: malformed YAML{where}: {problem}") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise InputError("", f"{path}: a case file must be a YAML mapping of keys, got {type(data).__name__}")
    try:
        data = apply_overrides(data, overrides)
    except InputError as exc:
        raise InputError("", f"{path}: {exc}") from None
    try:
        return Case.model_validate(data)
    except ValidationError as exc:
        raise InputError("", format_validation_error(path, overrides, exc)) from None
    except RecursionError:
        raise InputError("", f"{path}: the YAML refers to itself (a recursive anchor)") from None
