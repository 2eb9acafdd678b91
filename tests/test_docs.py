"""The user documents: the README is a front door, no document names an issue number, every
relative link resolves, the site's navigation holds every page, and the case reference that
the site generates (docs/hooks/case_reference.py) covers every key of the case schema."""

from __future__ import annotations

import importlib.util
import re
import types
import typing
from pathlib import Path

import pytest
import yaml
from pydantic import BaseModel

REPO = Path(__file__).resolve().parents[1]
DOCS = REPO / "docs"


def user_documents() -> list[Path]:
    """README.md, docs/**/*.md, cases/**/README*, outputs/README.md."""
    docs = [REPO / "README.md", *sorted(DOCS.rglob("*.md")), *sorted((REPO / "cases").rglob("README*"))]
    if (REPO / "outputs" / "README.md").exists():
        docs.append(REPO / "outputs" / "README.md")
    return docs


def _rel(p: Path) -> str:
    return str(p.relative_to(REPO))


FENCE = re.compile(r"^(```|~~~).*?^\1", re.S | re.M)
INLINE_CODE = re.compile(r"`[^`\n]*`")
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
ISSUE = [re.compile(r"\bissues?\s+(?:no\.?\s*)?#?\d+", re.I),     # "issue 14", "issues 10 and", "issue #3"
         re.compile(r"\(\s*issue\s+\d+[^)]*\)", re.I),            # "(issue 14)", "(issue 10, item 5)"
         re.compile(r"(?<![\w&/#])#\d+\b")]                        # "#12" in prose (not &#124; nor a colour)


def prose(text: str) -> str:
    """``text`` without its fenced code blocks and inline code."""
    return INLINE_CODE.sub("", FENCE.sub("", text))


def test_readme_is_a_front_door():
    n = len((REPO / "README.md").read_text().splitlines())
    assert n <= 200, f"README.md has {n} lines; at most 200 (the rest belongs in docs/)"


@pytest.mark.parametrize("doc", user_documents(), ids=_rel)
def test_no_issue_numbers_in_user_documents(doc):
    text = doc.read_text()
    hits = [(text.count("\n", 0, m.start()) + 1, m.group(0)) for rx in ISSUE for m in rx.finditer(text)]
    assert not hits, f"{_rel(doc)} names issue numbers (a user does not know the tracker): {hits[:5]}"


def test_no_issue_numbers_in_the_case_schema():
    """`adeptsim schema` (and the generated reference) carries the models' docstrings."""
    from adeptsim.spec import schema_json

    text = schema_json()
    hits = [m.group(0) for rx in ISSUE for m in rx.finditer(text)]
    assert not hits, f"adeptsim schema names issue numbers: {hits}"


@pytest.mark.parametrize("doc", [REPO / "README.md", *sorted(DOCS.rglob("*.md"))], ids=_rel)
def test_relative_links_resolve(doc):
    missing = []
    for target in LINK.findall(prose(doc.read_text())):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target, re.I) or target.startswith("#"):
            continue  # a URL (https:, mailto:) or an anchor of the same page
        path = target.split("#", 1)[0]
        if not (doc.parent / path).exists():
            missing.append(target)
    assert not missing, f"{_rel(doc)}: links to missing files {missing}"


def test_site_navigation_holds_every_page():
    config = yaml.safe_load((REPO / "mkdocs.yml").read_text())

    def pages(node):
        if isinstance(node, str):
            yield node
        elif isinstance(node, list):
            for item in node:
                yield from pages(item)
        elif isinstance(node, dict):
            for value in node.values():
                yield from pages(value)

    nav = set(pages(config["nav"]))
    on_disk = {str(p.relative_to(DOCS)) for p in DOCS.rglob("*.md") if "hooks" not in p.parts}
    assert nav == on_disk, f"in the nav but not on disk: {nav - on_disk}; on disk but not in the nav: {on_disk - nav}"
    assert "index.md" in nav


def _hook() -> types.ModuleType:
    spec = importlib.util.spec_from_file_location("case_reference_hook", DOCS / "hooks" / "case_reference.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _sections(annotation) -> list[type[BaseModel]]:
    """The pydantic models an annotation holds (``X``, ``X | None``)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    return [m for a in typing.get_args(annotation) for m in _sections(a)]


def schema_keys(model: type[BaseModel], prefix: str = "") -> list[str]:
    """Every dotted key of ``model``, sections and their keys, from the model's own fields."""
    keys = []
    for name, field in model.model_fields.items():
        keys.append(prefix + name)
        for sub in _sections(field.annotation):
            keys += schema_keys(sub, f"{prefix}{name}.")
    return keys


def test_generated_case_reference_covers_every_key():
    from adeptsim.spec import Case

    text = _hook().case_reference_markdown()
    keys = schema_keys(Case)
    assert {"robot.proximal.length", "profile.shaper.type", "robot.motors.max_torque", "control.kp",
            "optimize.constraints.settled", "sampling.rate"} <= set(keys)  # the walk reaches optional sections
    missing = [k for k in keys if f"| `{k}` |" not in text]
    assert not missing, f"the generated case reference lacks {missing}"


def test_case_reference_page_is_generated_by_the_hook():
    """The page holds the marker the hook replaces, and the hook is configured in mkdocs.yml."""
    hook = _hook()
    page = (DOCS / "case_reference.md").read_text()
    assert hook.MARKER in page
    config = yaml.safe_load((REPO / "mkdocs.yml").read_text())
    assert "docs/hooks/case_reference.py" in config["hooks"]
    rendered = hook.on_page_markdown(page, None, None, None)
    assert hook.MARKER not in rendered and "| `payload` |" in rendered


def _sources() -> list[Path]:
    return sorted((REPO / "src" / "adeptsim").rglob("*.py")) + sorted((REPO / "bench").glob("*.py"))


@pytest.mark.parametrize("src", _sources(), ids=_rel)
def test_no_issue_numbers_in_the_sources(src):
    """Module docstrings are the API pages of the site and help texts reach the terminal; a
    comment that points to the tracker points nowhere for a reader of a release."""
    text = src.read_text()
    hits = [(text.count("\n", 0, m.start()) + 1, m.group(0)) for rx in ISSUE for m in rx.finditer(text)]
    assert not hits, f"{_rel(src)} names issue numbers: {hits[:5]}"
