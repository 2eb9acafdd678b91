"""The stages of the toolchain; each module ``<name>_stage.py`` holds one stage's ``run_<stage>``
function and registers it in :data:`adeptsim.pipeline.STAGES` when imported.  The registry
imports a stage's module on first lookup (so a command loads only the stages it runs);
:func:`load_all` imports every ``*_stage`` module of this package."""

import importlib
import pkgutil


def load_all() -> None:
    """Import (and so register) every stage module of this package."""
    for info in pkgutil.iter_modules(__path__):
        if info.name.endswith("_stage"):
            importlib.import_module(f"{__name__}.{info.name}")
