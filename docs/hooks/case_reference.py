"""MkDocs hook: the case reference, generated from the case schema at build time.

``docs/case_reference.md`` holds the hand-written part of the page and the marker
``<!-- case-reference -->``; when the site is built (``make docs``), :func:`on_page_markdown`
replaces the marker with :func:`case_reference_markdown`: one table per section of the case,
every key with its type or allowed values, default, unit and allowed range, read from the
JSON schema that ``adeptsim schema`` prints (``adeptsim.spec.Case.model_json_schema()``).
The page therefore cannot go stale: a key added to the schema appears at the next build,
and ``tests/test_docs.py`` checks that every field of the model is in the table.

No plugin is needed: MkDocs loads this file through ``hooks:`` in ``mkdocs.yml``.
"""

from __future__ import annotations

import json
import re
from typing import Any

MARKER = "<!-- case-reference -->"

_UNIT = re.compile(r"\[([^\]]+)\]")


def _resolve(node: dict, defs: dict) -> dict:
    ref = node.get("$ref")
    return defs[ref.rsplit("/", 1)[1]] if ref else node


def _section_of(node: dict, defs: dict) -> dict | None:
    """The object schema of a field that is a section (directly, or optional), else None."""
    for branch in [node, *node.get("anyOf", [])]:
        if "$ref" in branch:
            return _resolve(branch, defs)
    return None


def _num(x: float) -> str:
    return str(x) if isinstance(x, int) else f"{x:g}"


def _bounds(node: dict) -> str:
    """The allowed interval of a number schema, e.g. ``[0.001, 10]``, ``> 0``, ``(0, 10]``."""
    lo, lo_open = (node["exclusiveMinimum"], True) if "exclusiveMinimum" in node else (node.get("minimum"), False)
    hi, hi_open = (node["exclusiveMaximum"], True) if "exclusiveMaximum" in node else (node.get("maximum"), False)
    if lo is None and hi is None:
        return ""
    if hi is None:
        return f"{'>' if lo_open else '>='} {_num(lo)}"
    if lo is None:
        return f"{'<' if hi_open else '<='} {_num(hi)}"
    return f"{'(' if lo_open else '['}{_num(lo)}, {_num(hi)}{')' if hi_open else ']'}"


def _kind(node: dict, defs: dict) -> tuple[str, str]:
    """(type or allowed values, allowed range) of a leaf schema."""
    if "anyOf" in node:
        parts = [b for b in node["anyOf"] if b.get("type") != "null"]
        kinds = [_kind(b, defs) for b in parts]
        kind = " or ".join(k for k, _ in kinds)
        if len(parts) < len(node["anyOf"]):
            kind += " (optional)"
        return kind, "; ".join(r for _, r in kinds if r)
    if "const" in node:
        return f"`{node['const']}`", ""
    if "enum" in node:
        return "one of " + ", ".join(f"`{v}`" for v in node["enum"]), ""
    t = node.get("type")
    if t == "array":
        items = node.get("prefixItems")
        if items:
            kinds = [_kind(i, defs) for i in items]
            kind = kinds[0][0] if len({k for k in kinds}) == 1 else ", ".join(k for k, _ in kinds)
            rng = kinds[0][1] if len({k for k in kinds}) == 1 else "; ".join(r for _, r in kinds)
            return f"{len(items)} x {kind}", (f"each {rng}" if rng else "")
        kind, rng = _kind(node.get("items", {}), defs)
        size = ""
        if "minItems" in node or "maxItems" in node:
            size = f", {node.get('minItems', 0)} to {node['maxItems']} items" if "maxItems" in node else \
                f", at least {node['minItems']} item{'s' if node['minItems'] != 1 else ''}"
        return f"list of {kind or 'values'}{size}", (f"each {rng}" if rng else "")
    if t == "object":
        return "mapping", ""
    if t == "string":
        rng = []
        if "pattern" in node:
            rng.append(f"pattern `{node['pattern']}`")
        if "maxLength" in node:
            rng.append(f"{node.get('minLength', 0)} to {node['maxLength']} characters")
        return "text", ", ".join(rng)
    if t in ("number", "integer"):
        return ("number" if t == "number" else "integer"), _bounds(node)
    if t == "boolean":
        return "true or false", ""
    return (str(t) if t else "any value"), ""


_ROLE = re.compile(r":[a-z]+:`~?([^`]+)`")


def _cell(text: str) -> str:
    """Docstring text as one table cell: Sphinx roles and double backticks as Markdown code."""
    text = _ROLE.sub(lambda m: f"`{m.group(1)}`", text).replace("``", "`")
    return " ".join(text.replace("|", "&#124;").split())


def _plain(v: Any) -> Any:
    if isinstance(v, float):
        return float(f"{v:.10g}")
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    return v


def _value(v: Any) -> str:
    if v is None:
        return "none"
    if isinstance(v, str):
        return f"`{v}`"
    if isinstance(v, float):
        return f"`{v:.10g}`"
    return f"`{json.dumps(_plain(v))}`"


def _rows(schema: dict, defs: dict, prefix: str, inherited: dict | None, out: list[tuple[str, list[str]]],
          section_title: str) -> None:
    """Append (section key, table rows) for the object ``schema`` at ``prefix`` and its sub-sections."""
    rows: list[str] = []
    out.append((section_title, rows))
    required = set(schema.get("required", []))
    for name, node in schema.get("properties", {}).items():
        key = f"{prefix}{name}"
        if "default" in node:
            default = node["default"]
        elif isinstance(inherited, dict) and name in inherited:
            default = inherited[name]
        else:
            default = "required" if name in required else None
        desc = node.get("description") or ""
        sub = _section_of(node, defs)
        if sub is not None:
            optional = any(b.get("type") == "null" for b in node.get("anyOf", []))
            what = "optional section" if optional else "section"
            shown = "absent" if default is None else "see its keys"
            rows.append(f"| `{key}` | {what} | {shown} | | | {_cell(desc or sub.get('description', ''))} |")
            _rows(sub, defs, key + ".", default if isinstance(default, dict) else None, out, key)
            continue
        kind, rng = _kind(node, defs)
        unit = _UNIT.search(desc)
        shown = "**required**" if default == "required" else _value(default)
        rows.append(f"| `{key}` | {_cell(kind)} | {shown} | {_cell(unit.group(1)) if unit else ''} | "
                    f"{_cell(rng)} | {_cell(desc)} |")


def case_reference_markdown() -> str:
    """The generated part of the case reference: a table per section, every key of the schema."""
    from adeptsim.spec import MAX_SAMPLES, MIN_SAMPLES, RENAMED_KEYS, Case

    schema = Case.model_json_schema()
    defs = schema.get("$defs", {})
    sections: list[tuple[str, list[str]]] = []
    _rows(schema, defs, "", None, sections, "top level")
    head = "| key | type / allowed values | default | unit | allowed range | meaning |\n|---|---|---|---|---|---|"
    parts = []
    for title, rows in sections:
        if not rows:
            continue
        parts.append(f"### `{title}`\n" if title != "top level" else "### Top-level keys\n")
        parts.append(head + "\n" + "\n".join(rows) + "\n")
    parts.append("### Sizes of a run\n")
    parts.append(f"`profile.cycle_time x sampling.rate` is at least {MIN_SAMPLES} samples per cycle, and "
                 f"`(profile.cycle_time + simulation.hold_time) x sampling.rate` at most {MAX_SAMPLES:,} time "
                 "samples per run (each is a time step of `simulate`); the message of a case beyond either "
                 "says which key to change and to what.\n")
    parts.append("### Old key names\n")
    parts.append("Accepted in this release with a warning, given alone (not together with the new name):\n\n"
                 + "\n".join(f"- `{old}` is now `{new}`" for old, new in RENAMED_KEYS.items()) + "\n")
    return "\n".join(parts)


def on_page_markdown(markdown: str, page, config, files) -> str:  # MkDocs hook (event signature)
    if MARKER in markdown:
        return markdown.replace(MARKER, case_reference_markdown())
    return markdown
