"""Registries of the motion laws and input shapers: YAML name -> class.

Adding a law or a shaper is one module and one ``@register_law`` / ``@register_shaper``;
the case schema (:mod:`adeptsim.spec`) takes its choices from these dictionaries
(:func:`law_names`, :func:`shaper_names`).  Kept free of numerical imports so that reading
the names is cheap.
"""

from __future__ import annotations

__all__ = ["LAWS", "SHAPERS", "register_law", "register_shaper", "law_names", "shaper_names"]

#: YAML name (``profile.law``) -> motion-law class.
LAWS: dict[str, type] = {}
#: YAML name (``profile.shaper.type``) -> input-shaper class.
SHAPERS: dict[str, type] = {}


def _registrar(table: dict[str, type], name: str):
    """Class decorator: set ``cls.name`` and register the class in ``table`` under ``name``."""

    def deco(cls):
        cls.name = name
        table[name] = cls
        return cls

    return deco


def register_law(name: str):
    """Class decorator: register a motion-law class under ``name``."""
    return _registrar(LAWS, name)


def register_shaper(name: str):
    """Class decorator: register an input-shaper class under ``name``."""
    return _registrar(SHAPERS, name)


def _loaded() -> None:
    from adeptsim import profile  # noqa: F401  (imports every law and shaper module)


def law_names() -> tuple[str, ...]:
    _loaded()
    return tuple(LAWS)


def shaper_names() -> tuple[str, ...]:
    _loaded()
    return tuple(SHAPERS)
