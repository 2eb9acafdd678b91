"""The stage registry: each stage is a plain function ``run(case, upstream, **options) ->
StageResult`` registered with the case sections it reads, the upstream stages it reads and a
function that names the options which change its result.

The registry imports a stage's module on first lookup (``adeptsim.stages.<name>_stage``, so a
command loads only the stages it runs); listing it imports every stage module.  A stage's
options are the keyword-only parameters of its ``run`` (:func:`options_of`): the one
declaration that every command's flags, :func:`adeptsim.study.evaluate.evaluate` and a
sweep's ``options`` follow.
"""

from __future__ import annotations

import importlib
import inspect
from dataclasses import dataclass, field
from typing import Callable

from ..artifacts import StageResult
from ..errors import InputError
from ..spec import Case

StageFn = Callable[..., StageResult]


@dataclass(frozen=True)
class Stage:
    name: str
    #: the case sections (dotted keys) it reads, or ``case -> sections`` when that depends on the case
    sections: tuple[str, ...] | Callable[[Case], tuple[str, ...]]
    upstream: tuple[str, ...]
    run: StageFn
    #: ``(case, options) -> dict``: the resolved options that change the result (its identity).
    key: Callable[[Case, dict], dict] | None = None
    #: option name -> extra upstream stages it makes the stage read (``modal --along`` reads ``ik``).
    option_upstream: dict[str, tuple[str, ...]] = field(default_factory=dict)
    #: ``key dict -> str``: readable suffix of the artefact's name in the case folder.
    variant: Callable[[dict], str] | None = None


class _StageRegistry(dict):
    """The stage registry, filled on first use so that a command imports only the stages it
    runs (a lean start): looking up ``name`` imports ``adeptsim.stages.<name>_stage``, which
    registers itself; listing or testing membership imports every stage module."""

    def _load_all(self) -> None:
        load_all()

    def __missing__(self, name: str) -> Stage:
        module = f"{__package__}.{name}_stage"
        try:
            importlib.import_module(module)
        except ModuleNotFoundError as exc:
            if exc.name != module:
                raise
        if not dict.__contains__(self, name):
            self._load_all()
        if not dict.__contains__(self, name):
            raise KeyError(name)
        return dict.get(self, name)

    def __contains__(self, name: object) -> bool:
        self._load_all()
        return dict.__contains__(self, name)

    def __iter__(self):
        self._load_all()
        return dict.__iter__(self)

    def __len__(self) -> int:
        self._load_all()
        return dict.__len__(self)

    def keys(self):
        self._load_all()
        return dict.keys(self)

    def values(self):
        self._load_all()
        return dict.values(self)

    def items(self):
        self._load_all()
        return dict.items(self)


STAGES: dict[str, Stage] = _StageRegistry()


def load_all() -> None:
    """Import (and so register) every stage module of :mod:`adeptsim.stages`."""
    import pkgutil

    from . import __path__ as stage_path

    for info in pkgutil.iter_modules(stage_path):
        if info.name.endswith("_stage"):
            importlib.import_module(f"{__package__}.{info.name}")


def register(name: str, sections: tuple[str, ...], upstream: tuple[str, ...] = (), *,
             key: Callable[[Case, dict], dict] | None = None,
             option_upstream: dict[str, tuple[str, ...]] | None = None,
             variant: Callable[[dict], str] | None = None):
    """Decorator registering ``fn`` as stage ``name``."""

    def deco(fn: StageFn) -> StageFn:
        STAGES[name] = Stage(name, sections, upstream, fn, key, dict(option_upstream or {}), variant)
        return fn

    return deco


# ---- options ----------------------------------------------------------------------------------

#: Keyword arguments of a stage's ``run`` that follow a run (a progress bar, a log) and change
#: nothing in its result: no options of the stage.
RUN_OPTIONS = ("progress", "log")
#: Options of a command that select another stage: ``adeptsim ik --workspace`` (``workspace``
#: in a sweep's or ``evaluate``'s options) is the ``workspace`` stage.
STAGE_SWITCHES = {"ik": ("workspace", "workspace")}


def options_of(stage: str) -> tuple[str, ...]:
    """The options of ``stage``: the keyword-only parameters of its ``run`` (the one
    declaration; every command's flags, ``evaluate`` and a sweep's ``options`` take these)."""
    params = inspect.signature(STAGES[stage].run).parameters.values()
    return tuple(p.name for p in params if p.kind is p.KEYWORD_ONLY and p.name not in RUN_OPTIONS)


def stage_options(stage: str, options: dict | None) -> tuple[str, dict]:
    """The registered stage and its options for ``stage`` and the command-like ``options``
    (``ik`` with ``workspace=True`` is the ``workspace`` stage); options left at None or
    False are dropped (their defaults).  Raises :class:`InputError` (field ``stage`` or
    ``options``)."""
    if stage not in STAGES:
        raise InputError("stage", f"unknown stage '{stage}'; allowed: {', '.join(sorted(STAGES))}")
    if options is not None and not isinstance(options, dict):
        raise InputError("options", f"a mapping of the stage's options, got {type(options).__name__}")
    opts = dict(options or {})
    switch = STAGE_SWITCHES.get(stage)
    if switch is not None and opts.pop(switch[0], False):
        stage = switch[1]
    allowed = options_of(stage)
    unknown = sorted(set(opts) - set(allowed) - ({switch[0]} if switch else set()))
    if unknown:
        shown = ", ".join(allowed + ((switch[0],) if switch else ())) or "none"
        raise InputError("options", f"unknown option(s) {', '.join(unknown)} for stage '{stage}'; allowed: {shown}")
    return stage, {k: v for k, v in opts.items() if v is not None and v is not False}


