"""adeptsim: vibration-aware trajectory design for an elastic planar five-bar robot.

``adeptsim.evaluate`` and ``adeptsim.evaluate_many`` (the in-process API,
:mod:`adeptsim.study.evaluate`) are imported on first use, so ``import adeptsim`` stays light.
"""

__version__ = "0.1.0"

_LAZY = {"evaluate": "adeptsim.study.evaluate", "evaluate_many": "adeptsim.study.evaluate"}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'adeptsim' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + list(_LAZY))
