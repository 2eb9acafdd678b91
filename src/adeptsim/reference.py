"""Access to the thesis's printed values (``data/thesis_reference.yaml``).

These numbers are used only for comparison (tests, report), never as results.
"""

from __future__ import annotations

from functools import lru_cache
from importlib import resources

import yaml


@lru_cache(maxsize=1)
def load() -> dict:
    """Return the parsed reference file as a dict (cached; do not mutate)."""
    text = resources.files("adeptsim").joinpath("data/thesis_reference.yaml").read_text()
    return yaml.safe_load(text)
