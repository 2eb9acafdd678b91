"""MkDocs hook: Sphinx cross-reference roles in docstrings, read as code.

The package's docstrings (rendered by mkdocstrings on the Python API page) refer to other
objects the Sphinx way, ``:func:`adeptsim.path.build_cycle``` or ``:class:`~adeptsim.errors.InputError```;
Markdown renders that as the role's name followed by code.  This hook drops the role and,
for ``~``, keeps the last component, so the page shows ``build_cycle``-style code only.
"""

from __future__ import annotations

import re

_ROLE = re.compile(r":(?:py:)?(?:class|func|meth|mod|data|attr|exc|obj|const):<code>(~?)([^<]*)</code>")


def _code(m: re.Match) -> str:
    name = m.group(2)
    return f"<code>{name.rsplit('.', 1)[-1] if m.group(1) else name}</code>"


def on_page_content(html: str, page, config, files) -> str:  # MkDocs hook (event signature)
    return _ROLE.sub(_code, html)
