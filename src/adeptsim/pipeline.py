"""Stage registry, artefact identity and the store that chains stages (layout in ``docs/artifacts.md``).

A stage is a plain function ``run(case, upstream, **options) -> StageResult`` plus the case
sections it reads, the upstream stages it reads and a function that names the options which
change its result.  The **identity** of a stage's artefact is the hash of everything it reads:
its case sections, its result-changing options and the identities of its upstream artefacts.
Equal identities are one artefact: it is computed once, kept in the content-addressed store
``<root>/.store/<stage>/<identity>.h5`` and shown in the case folder ``<root>/<case>/`` under a
readable name (a hard link, or a copy whose ``case_yaml`` names the case that asked for it).
A stage is reused wherever its identity is unchanged: a ``--set`` of a key a stage does not
read reuses that stage's artefact.  Adding a stage is one module and one ``register``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from .artifacts import SCHEMA_VERSION, StageResult
from .canonical import digest, jsonable
from .errors import InputError
from .spec import Case

StageFn = Callable[..., StageResult]
#: Folder of the content-addressed store under the output root.
STORE = ".store"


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
        from . import stages

        stages.load_all()

    def __missing__(self, name: str) -> Stage:
        import importlib

        module = f"{__package__}.stages.{name}_stage"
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
    import inspect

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


# ---- identity ------------------------------------------------------------------------------------


def upstream_of(stage: str, options: dict | None = None) -> tuple[str, ...]:
    st = STAGES[stage]
    extra = tuple(u for opt, ups in st.option_upstream.items() if (options or {}).get(opt) for u in ups)
    return st.upstream + tuple(u for u in extra if u not in st.upstream)


def sections_of(stage: str, case: Case) -> tuple[str, ...]:
    """The case sections ``stage`` reads for ``case`` (``sections`` may be a function of the
    case: a law that reads the robot makes the robot an input of ``profile``)."""
    secs = STAGES[stage].sections
    return tuple(secs(case)) if callable(secs) else tuple(secs)


def option_key(stage: str, case: Case, options: dict | None = None) -> dict:
    """The resolved result-changing options of ``stage`` (part of its identity and its JSON)."""
    st = STAGES[stage]
    return jsonable(st.key(case, dict(options or {}))) if st.key else {}


def identity(stage: str, case: Case, options: dict | None = None) -> str:
    """Hash (16 hex) of the inputs ``stage`` reads: its case sections, its options that change
    the result and its upstream artefacts' identities (upstream stages run with their defaults)."""
    st = STAGES[stage]
    return digest({
        "stage": stage,
        "schema_version": SCHEMA_VERSION,
        "sections": case.section_hash(sections_of(stage, case)),
        "options": option_key(stage, case, options),
        "upstream": {u: identity(u, case) for u in upstream_of(stage, options)},
    })


# ---- layout --------------------------------------------------------------------------------------


def case_folder(case: Case, root: Path = Path("outputs"), base: Case | None = None) -> Path:
    """``<root>/<name>`` for the case as written, ``base`` (overrides that change nothing
    included); ``<root>/<name>-<8 hex of the resolved case>`` for a case that differs from
    ``base`` (or without a base), so that every distinct case has its own folder."""
    if base is not None and base.full_hash() == case.full_hash():
        return Path(root) / case.name
    return Path(root) / f"{case.name}-{case.full_hash()[:8]}"


def output_dir(case: Case, overrides: list[str] | None, root: Path = Path("outputs"),
               base: Case | None = None) -> Path:
    """The case folder of ``case`` loaded with ``overrides``; ``base``, the case without them,
    tells whether they change anything (without it, overrides are taken to change the case)."""
    if not overrides:
        return Path(root) / case.name
    return case_folder(case, root, base)


def view_name(stage: str, case: Case, options: dict | None = None) -> str:
    """File name of the artefact in its case folder: ``<stage>.h5`` with the default options,
    ``<stage>-<variant>.h5`` otherwise (e.g. ``simulate-nonlinear.h5``)."""
    st = STAGES[stage]
    key = option_key(stage, case, options)
    if key == option_key(stage, case, {}):
        return f"{stage}.h5"
    suffix = st.variant(key) if st.variant else digest(key, 8)
    return f"{stage}-{suffix}.h5"


def default_artifact(out_dir: Path, stage: str, case: Case | None = None, options: dict | None = None) -> Path:
    return Path(out_dir) / (view_name(stage, case, options) if case is not None else f"{stage}.h5")


def store_path(root: Path, stage: str, ident: str) -> Path:
    return Path(root) / STORE / stage / f"{ident}.h5"


def in_store(path: Path) -> bool:
    return STORE in Path(path).parts


def cached_stages() -> set[str]:
    """Stages whose results other stages read (worth keeping in memory across cases)."""
    ups = {u for st in STAGES.values() for u in st.upstream}
    return ups | {u for st in STAGES.values() for us in st.option_upstream.values() for u in us}
