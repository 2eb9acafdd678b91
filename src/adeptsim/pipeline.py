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

import hashlib
import json
import os
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from .artifacts import (SCHEMA_VERSION, Artifact, StageResult, jsonable, memory_artifact, peek_identity,
                        peek_input_hash, read_artifact, restamp_case, write_artifact)
from .errors import ArtifactError
from .spec import Case

StageFn = Callable[..., StageResult]
#: Folder of the content-addressed store under the output root.
STORE = ".store"


@dataclass(frozen=True)
class Stage:
    name: str
    sections: tuple[str, ...]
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


def _hash(obj: Any) -> str:
    text = json.dumps(jsonable(obj), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


# ---- identity ------------------------------------------------------------------------------------


def upstream_of(stage: str, options: dict | None = None) -> tuple[str, ...]:
    st = STAGES[stage]
    extra = tuple(u for opt, ups in st.option_upstream.items() if (options or {}).get(opt) for u in ups)
    return st.upstream + tuple(u for u in extra if u not in st.upstream)


def option_key(stage: str, case: Case, options: dict | None = None) -> dict:
    """The resolved result-changing options of ``stage`` (part of its identity and its JSON)."""
    st = STAGES[stage]
    return jsonable(st.key(case, dict(options or {}))) if st.key else {}


def identity(stage: str, case: Case, options: dict | None = None) -> str:
    """Hash (16 hex) of the inputs ``stage`` reads: its case sections, its options that change
    the result and its upstream artefacts' identities (upstream stages run with their defaults)."""
    st = STAGES[stage]
    return _hash({
        "stage": stage,
        "schema_version": SCHEMA_VERSION,
        "sections": case.section_hash(st.sections),
        "options": option_key(stage, case, options),
        "upstream": {u: identity(u, case) for u in upstream_of(stage, options)},
    })


#: Kept for readers of older code: the identity is what ``input_hash`` records.
input_hash = identity


# ---- layout --------------------------------------------------------------------------------------


def case_folder(case: Case, root: Path = Path("outputs"), base: Case | None = None) -> Path:
    """``<root>/<name>`` for a case file as written (or overrides that change nothing);
    ``<root>/<name>-<8 hex of the resolved case>`` for a case changed by overrides or given
    as data, so that every distinct case has its own folder and equal cases share one."""
    if base is not None and base.full_hash() == case.full_hash():
        return Path(root) / case.name
    return Path(root) / f"{case.name}-{case.full_hash()[:8]}"


def output_dir(case: Case, overrides: list[str] | None, root: Path = Path("outputs"),
               base: Case | None = None) -> Path:
    """The case folder of ``case`` loaded with ``overrides`` (``base``: the case without them)."""
    if not overrides:
        return Path(root) / case.name
    return case_folder(case, root, base if base is not None else case)


def view_name(stage: str, case: Case, options: dict | None = None) -> str:
    """File name of the artefact in its case folder: ``<stage>.h5`` with the default options,
    ``<stage>-<variant>.h5`` otherwise (e.g. ``simulate-nonlinear.h5``)."""
    st = STAGES[stage]
    key = option_key(stage, case, options)
    if key == option_key(stage, case, {}):
        return f"{stage}.h5"
    suffix = st.variant(key) if st.variant else _hash(key)[:8]
    return f"{stage}-{suffix}.h5"


def default_artifact(out_dir: Path, stage: str, case: Case | None = None, options: dict | None = None) -> Path:
    return Path(out_dir) / (view_name(stage, case, options) if case is not None else f"{stage}.h5")


def store_path(root: Path, stage: str, ident: str) -> Path:
    return Path(root) / STORE / stage / f"{ident}.h5"


def in_store(path: Path) -> bool:
    return STORE in Path(path).parts


# ---- running -------------------------------------------------------------------------------------


@dataclass
class Context:
    """How :func:`obtain` finds and keeps artefacts.  ``write=False``: nothing touches the disk
    (upstream results live in ``cache`` only)."""

    root: Path = Path("outputs")
    folder: Path | None = None
    write: bool = True
    explicit: dict[str, Path] = field(default_factory=dict)
    log: Callable[[str], None] | None = None
    cache: Any = None  # mapping identity -> Artifact (e.g. an LRU); None: no memory cache
    runs: dict[str, int] = field(default_factory=dict)  # stage -> times it was computed here

    def say(self, msg: str) -> None:
        if self.log:
            self.log(msg)


def check_artifact(path: Path, stage: str, case: Case, options: dict | None = None) -> Artifact:
    """Read an artefact given explicitly and refuse it if it was made from other inputs."""
    art = read_artifact(path, stage)
    expected = identity(stage, case, options)
    if art.input_hash != expected:
        secs = ", ".join(STAGES[stage].sections)
        raise ArtifactError(
            f"{path}: this '{stage}' artefact was made from a different case or options "
            f"(sections {secs}; identity {art.input_hash}, this case needs {expected}); "
            f"re-run `adeptsim {stage}` for this case or drop the option"
        )
    return art


def _from_store(stage: str, ident: str, ctx: Context) -> Artifact | None:
    if not ctx.write:
        return None
    sp = store_path(ctx.root, stage, ident)
    if peek_input_hash(sp, stage) != ident:
        return None
    try:
        return read_artifact(sp, stage)
    except ArtifactError:
        return None


def _compute(stage: str, case: Case, options: dict, upstream: dict[str, Artifact], ident: str,
             ctx: Context, run_options: dict) -> Artifact:
    st = STAGES[stage]
    key = option_key(stage, case, options)
    result = st.run(case, upstream, **options, **run_options)
    ctx.runs[stage] = ctx.runs.get(stage, 0) + 1
    prov = dict(stage=stage, case_yaml=case.to_yaml(), case_hash=case.full_hash(), input_hash=ident,
                upstream={u: a.input_hash for u, a in upstream.items()}, options=key)
    if not ctx.write:
        return memory_artifact(result=result, **prov)
    path = write_artifact(store_path(ctx.root, stage, ident), result=result, **prov)
    return read_artifact(path, stage)


def obtain(stage: str, case: Case, ctx: Context, options: dict | None = None, *,
           reuse: bool = True, **run_options: Any) -> Artifact:
    """The artefact of ``stage`` for ``case`` and ``options``: an explicit file (checked), the
    memory cache, the store, or computed now (after its upstream, recursively).  ``run_options``
    (e.g. ``progress``) reach the stage function but not the identity."""
    options = dict(options or {})
    if stage in ctx.explicit:
        return check_artifact(ctx.explicit[stage], stage, case, options)
    ident = identity(stage, case, options)
    if reuse and ctx.cache is not None and ident in ctx.cache:
        return ctx.cache[ident]
    art = _from_store(stage, ident, ctx) if reuse else None
    if art is None:
        upstream = {}
        for u in upstream_of(stage, options):
            u_ident = identity(u, case)
            fresh = (u in ctx.explicit or (ctx.cache is not None and u_ident in ctx.cache)
                     or (ctx.write and peek_input_hash(store_path(ctx.root, u, u_ident), u) == u_ident))
            show_it = ctx.write and ctx.folder is not None and u not in ctx.explicit
            if not fresh:
                where = ctx.folder / view_name(u, case) if show_it else f"identity {u_ident}"
                ctx.say(f"running upstream stage '{u}' -> {where}")
            upstream[u] = obtain(u, case, ctx)
            if show_it and upstream[u].path is not None:
                upstream[u] = show(upstream[u], ctx.folder / view_name(u, case), case, ctx)
        art = _compute(stage, case, options, upstream, ident, ctx, run_options)
    if ctx.cache is not None and stage in cached_stages():
        ctx.cache[ident] = art
    return art


def cached_stages() -> set[str]:
    """Stages whose results other stages read (worth keeping in memory)."""
    ups = {u for st in STAGES.values() for u in st.upstream}
    ups |= {u for st in STAGES.values() for us in st.option_upstream.values() for u in us}
    return ups


# ---- showing an artefact in a case folder (or at -o) ----------------------------------------------


def guard_target(target: Path, ident: str | None = None) -> None:
    """Refuse a target that would lose something: a folder, a file that is not an adeptsim
    artefact, a file in the store, or an artefact of other inputs (``ident`` given)."""
    target = Path(target)
    if in_store(target):
        raise ArtifactError(f"{target}: is inside the artefact store ({STORE}/); choose another output")
    if not target.exists() and not target.is_symlink():
        return
    if target.is_dir():
        raise ArtifactError(f"{target}: output is a directory; give a file name with -o")
    found = peek_identity(target)
    if found is None:
        raise ArtifactError(f"{target}: exists and is not an adeptsim artefact; refusing to overwrite it")
    if ident is not None and found[1] != ident:
        raise ArtifactError(f"{target}: holds a '{found[0]}' artefact of other inputs (identity {found[1]}); refusing to "
                            f"replace it: choose another -o or remove the file")


def _adopt(path: Path, root: Path) -> None:
    """Keep the artefact at ``path`` in the store before its name is reused (nothing is lost)."""
    found = peek_identity(path)
    if found is not None:
        sp = store_path(root, *found)
        if not sp.exists():
            sp.parent.mkdir(parents=True, exist_ok=True)
            _link_or_copy(path, sp)


def _link_or_copy(src: Path, dst: Path) -> None:
    tmp = dst.with_name(f".{dst.name}.tmp-{os.getpid()}")
    try:
        try:
            os.link(src, tmp)
        except OSError:
            shutil.copy2(src, tmp)
        os.replace(tmp, dst)
    finally:
        if tmp.exists():
            tmp.unlink()


def show(art: Artifact, target: Path, case: Case, ctx: Context) -> Artifact:
    """Make ``target`` show the stored artefact ``art`` (a hard link when it was made for this very
    case, else a copy stamped with this case's YAML); returns the artefact read at ``target``."""
    target = Path(target)
    if target.exists() and peek_input_hash(target, art.stage) == art.input_hash:
        try:
            shown = read_artifact(target, art.stage)
            if shown.case_hash == case.full_hash():
                return shown
        except ArtifactError:
            pass
    if target.exists():
        guard_target(target)  # a user's file or a folder is never replaced
        _adopt(target, ctx.root)
        ctx.say(f"{target} held other inputs (kept in the store); now showing {art.input_hash}")
    target.parent.mkdir(parents=True, exist_ok=True)
    if art.case_hash == case.full_hash():
        _link_or_copy(art.path, target)
    else:
        restamp_case(art.path, target, case.to_yaml(), case.full_hash())
    return read_artifact(target, art.stage)


def run_stage(stage: str, case: Case, *, root: Path = Path("outputs"), folder: Path | None = None,
              output: Path | None = None, options: dict | None = None, explicit: dict[str, Path] | None = None,
              log: Callable[[str], None] | None = None, cache: Any = None, reuse: bool = True,
              **run_options: Any) -> Artifact:
    """Run ``stage`` for ``case`` as the CLI does: upstream from the store (computed when
    missing), the stage itself reused when its identity is stored (``reuse``), shown in the case
    folder (``folder``, default ``<root>/<name>``) or written to ``output``.  Returns the artefact
    read at the path shown."""
    folder = Path(folder) if folder is not None else Path(root) / case.name
    ctx = Context(root=Path(root), folder=folder, explicit={k: Path(v) for k, v in (explicit or {}).items() if v},
                  log=log, cache=cache)
    ident = identity(stage, case, options)
    target = Path(output) if output is not None else folder / view_name(stage, case, options)
    if output is not None:
        guard_target(target, ident)
    elif target.exists():
        guard_target(target)
    if reuse and _from_store(stage, ident, ctx) is not None:
        ctx.say(f"up to date: {target} (identity {ident}, same inputs)")
    art = obtain(stage, case, ctx, options, reuse=reuse, **run_options)
    return show(art, target, case, ctx)


#: Keyword arguments of a stage call that do not change its result (never in the identity).
RUN_OPTIONS = ("progress", "log")


def run_for_cli(stage: str, case_file: Path, sets: list[str], output: Path | None,
                explicit: dict[str, Path] | None = None, log: Callable[[str], None] | None = None,
                root: Path = Path("outputs"), **options: Any) -> Artifact:
    """The body of a stage command: load the case (with ``--set`` overrides), run the stage
    into its case folder (``<root>/<name>``, or ``<root>/<name>-<hash>`` when the overrides
    change the case) or to ``output``; the artefact returned has the path shown."""
    from .spec import load_case

    case = load_case(case_file, sets)
    base = load_case(case_file) if sets else case
    run_opts = {k: options.pop(k) for k in RUN_OPTIONS if k in options}
    opts = {k: v for k, v in options.items() if v is not None and v is not False}
    return run_stage(stage, case, root=root, folder=case_folder(case, root, base), output=output,
                     options=opts, explicit=explicit, log=log, **run_opts)
