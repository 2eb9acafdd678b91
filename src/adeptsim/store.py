"""The artefact store: obtain a stage's artefact by its identity, compute it when missing, and
show it in a case folder (layout in ``docs/artifacts.md``).

``<root>/.store/<stage>/<identity>.h5`` holds one artefact per identity
(:func:`adeptsim.pipeline.identity`); the case folder ``<root>/<case>/`` shows each stage a
run used under a readable name (:func:`adeptsim.pipeline.view_name`): a hard link to the stored
file (no bytes copied, whichever case the stored file was made for), and ``case.yaml``, the
folder's case and the identity of each view (:func:`adeptsim.artifacts.write_case_record`),
through which :func:`adeptsim.artifacts.read_artifact` gives a view this folder's case.

A case folder changes only when a whole run has succeeded, and at once: the views a run
needs are collected while it runs (``Context.views``) and installed at its end
(:func:`_install`), under the folder's lock (:func:`adeptsim.atomic.locked`), so concurrent
runs of cases with one name install one after the other and a failed run leaves the folder as
it was (what it computed stays in the store).  A folder that showed another case (the case
file was edited) then shows only this one: the other case's views that this run does not
replace are removed, each kept in the store first.  A view is only ever replaced after the
artefact it showed is in the store, so no run loses an artefact of other inputs.  A file that
is not an adeptsim artefact is never replaced; a damaged artefact (empty, or HDF5 that cannot be
read: :func:`adeptsim.artifacts.damage`) in the store, or under a view's name in a case
folder, is recomputed (or linked again to the store) with a note.  ``-o FILE`` writes the
requested artefact to FILE only, under FILE's lock from the check that FILE holds no
artefact of other inputs to the rename.

A run opens many small files only to read their root attributes (is the stored file there,
what does a view show); :class:`Context` keeps what it has read for the length of one run and
forgets a path when the run writes it.
"""

from __future__ import annotations

import inspect
import os
import shutil
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable

from .atomic import atomic_path, locked, temporary_name, write_errors
from .artifacts import (Artifact, damage, memory_artifact, peek_attrs, peek_case_yaml, read_artifact,
                        read_case_record, restamp_case, write_artifact, write_case_record, write_h5)
from .errors import ArtifactError, InputError
from .pipeline import (RUN_OPTIONS, STAGES, STORE, case_folder, cached_stages, identity, in_store, is_view_name,
                       option_key, sections_of, store_path, upstream_of, view_name)
from .spec import Case, load_case
from .stages.keys import case_error


@dataclass
class Context:
    """How :func:`obtain` finds and keeps artefacts.  ``write=False``: nothing touches the disk
    (results live in ``cache`` only)."""

    root: Path = Path("outputs")
    folder: Path | None = None
    write: bool = True
    explicit: dict[str, Path] = field(default_factory=dict)
    log: Callable[[str], None] | None = None
    cache: Any = None  # mapping identity -> Artifact (e.g. an LRU); None: no memory cache
    #: the views this run shows in ``folder`` (view -> stored file), installed at its end
    views: dict[Path, Path] = field(default_factory=dict)
    #: the stored files this run wrote (a damaged view shown again is "recomputed")
    computed: set[Path] = field(default_factory=set)
    installing: bool = False
    #: the ``-o`` file of this run (never taken for another case's view)
    output: Path | None = None
    _peeked: dict = field(default_factory=dict, repr=False)
    _damaged: set[Path] = field(default_factory=set, repr=False)

    def say(self, msg: str) -> None:
        if self.log:
            self.log(msg)

    def peek(self, path: Path) -> dict[str, str] | None:
        """:func:`peek_attrs` of ``path``, read once per run (see :meth:`forget`)."""
        key = str(path)
        if key not in self._peeked:
            self._peeked[key] = peek_attrs(path)
        return self._peeked[key]

    def forget(self, path: Path) -> None:
        """``path`` was written: read its attributes again when next asked."""
        self._peeked.pop(str(path), None)

    def damaged(self, path: Path, reason: str | None = None) -> bool:
        """Whether the stored file ``path`` is damaged (say so once, it is recomputed)."""
        reason = reason or damage(path)
        if reason and path not in self._damaged:
            self._damaged.add(path)
            self.say(f"{path} was damaged ({reason}); recomputed")
        return path in self._damaged

    def stored(self, stage: str, ident: str) -> Path | None:
        """The stored file of ``ident``, or None."""
        if not self.write:
            return None
        sp = store_path(self.root, stage, ident)
        a = self.peek(sp)
        if a is None and sp.exists():  # everything in the store is adeptsim's: unreadable is damaged
            self.damaged(sp, damage(sp) or "not a readable adeptsim artefact")
        return sp if a is not None and a["stage"] == stage and a["identity"] == ident else None


def check_artifact(path: Path, stage: str, case: Case, options: dict | None = None) -> Artifact:
    """Read an artefact given explicitly and refuse it if it was made from other inputs."""
    art = read_artifact(path, stage)
    expected = identity(stage, case, options)
    if art.identity != expected:
        secs = ", ".join(sections_of(stage, case))
        raise ArtifactError(
            f"{path}: this '{stage}' artefact was made from a different case or options "
            f"(sections {secs}; identity {art.identity}, this case needs {expected}); "
            f"re-run `adeptsim {stage}` for this case or drop the option")
    return art


def _read_stored(stage: str, ident: str, ctx: Context) -> Artifact | None:
    sp = ctx.stored(stage, ident)
    if sp is None:
        return None
    try:
        return read_artifact(sp, stage)
    except ArtifactError as exc:  # its attributes read, its datasets do not
        ctx.damaged(sp, str(exc).removeprefix(f"{sp}: "))
        return None


def _upstream(stage: str, case: Case, options: dict, ctx: Context) -> dict[str, Artifact]:
    """The upstream artefacts of ``stage`` (computed when missing), to be shown in the case folder."""
    ups = {}
    for u in upstream_of(stage, options):
        u_ident = identity(u, case)
        in_memory = ctx.cache is not None and u_ident in ctx.cache
        fresh = u in ctx.explicit or ctx.stored(u, u_ident) or (in_memory and not ctx.write)
        view = ctx.folder / view_name(u, case) if ctx.write and ctx.folder is not None else None
        if not fresh:
            ctx.say(f"running upstream stage '{u}' -> {view if view is not None else f'identity {u_ident}'}")
        ups[u] = obtain(u, case, ctx)
        if view is not None and u not in ctx.explicit and ups[u].path is not None:
            ctx.views[view] = ups[u].path
    return ups


def _compute(stage: str, case: Case, options: dict, ctx: Context, dest: Path | None,
             run_options: dict, keep_existing: bool = True) -> Artifact:
    """Run ``stage`` (after its upstream) and write it to ``dest`` (None: in memory only);
    ``keep_existing``: see :func:`_write`."""
    upstream = _upstream(stage, case, options, ctx)
    fn = STAGES[stage].run
    if ctx.log is not None and "log" not in run_options and "log" in inspect.signature(fn).parameters:
        run_options = {**run_options, "log": ctx.log}
    try:
        result = fn(case, upstream, **options, **run_options)
    except InputError as exc:  # the core names its own parameter: name the case key instead
        mapped = case_error(stage, exc)
        if mapped is exc:
            raise
        raise mapped from exc
    prov = dict(stage=stage, case_yaml=case.to_yaml(), case_hash=case.full_hash(),
                identity=identity(stage, case, options), options=option_key(stage, case, options),
                upstream={u: a.identity for u, a in upstream.items()})
    art = memory_artifact(result=result, **prov)
    if dest is None:
        return art
    art = _write(stage, art, dest, keep_existing and dest not in ctx._damaged)
    ctx.forget(dest)
    ctx.computed.add(dest)
    return art


def _fields(stage: str, art: Artifact) -> dict:
    return dict(stage=stage, case_yaml=art.case_yaml, case_hash=art.case_hash, identity=art.identity,
                upstream=art.upstream, result=art.result, options=art.options)


def _write(stage: str, art: Artifact, dest: Path, keep_existing: bool = True) -> Artifact:
    """Write the in-memory artefact ``art`` to ``dest`` (atomically); returns it with its path
    (the same arrays and JSON as reading the file back, without the read).

    A store file is created only if absent (first writer wins): when another process (a
    sweep's other worker) has stored the same identity meanwhile and ``keep_existing``, its
    file stays, so that the views linked to it and those linked now are one file; a file of
    other inputs under that name (a stale store, a damaged file) is replaced.  A write the file
    system refuses raises :class:`~adeptsim.atomic.WriteError` naming ``dest``."""
    if not in_store(dest):
        return replace(art, path=write_artifact(dest, **_fields(stage, art)))
    new = temporary_name(dest)  # removed with the worker's temporaries (atomic.temporaries_of)
    try:
        with write_errors(dest):
            dest.parent.mkdir(parents=True, exist_ok=True)
            write_h5(new, **_fields(stage, art))
            new.chmod(0o444)  # a stored artefact (and its hard-linked views) is not written in place
            try:
                os.link(new, dest)
            except FileExistsError:
                found = peek_attrs(dest)
                if not keep_existing or found is None or found["stage"] != stage or found["identity"] != art.identity:
                    os.replace(new, dest)
    finally:
        if new.exists():
            new.unlink()
    return replace(art, path=dest)


def obtain(stage: str, case: Case, ctx: Context, options: dict | None = None, *,
           reuse: bool = True, **run_options: Any) -> Artifact:
    """The artefact of ``stage`` for ``case`` and ``options``: an explicit file (checked), the
    memory cache, the store, or computed now into the store (after its upstream, recursively).
    ``run_options`` (e.g. ``progress``) reach the stage function but not the identity."""
    options = dict(options or {})
    if stage in ctx.explicit:
        return check_artifact(ctx.explicit[stage], stage, case, options)
    ident = identity(stage, case, options)
    art = ctx.cache.get(ident) if reuse and ctx.cache is not None else None
    if art is not None and ctx.write:
        # the memory cache outlives folders: use it for this root only if the store has the file
        sp = ctx.stored(stage, ident)
        if sp is not None:
            art = replace(art, path=sp)
        elif art.result is not None:  # computed in memory before: write it (and its upstream) here
            _upstream(stage, case, options, ctx)
            sp = store_path(ctx.root, stage, ident)
            art = _write(stage, art, sp, sp not in ctx._damaged)
            ctx.forget(sp)
            ctx.computed.add(sp)
        else:
            art = None
    elif art is None and reuse:
        art = _read_stored(stage, ident, ctx)
    if art is None:
        dest = store_path(ctx.root, stage, ident) if ctx.write else None
        art = _compute(stage, case, options, ctx, dest, run_options, keep_existing=reuse)
    if ctx.cache is not None and stage in cached_stages():
        ctx.cache[ident] = art
    return art


# ---- case folders and -o ---------------------------------------------------------------------------


def guard_target(target: Path, ident: str | None = None, *, view: bool = False) -> str | None:
    """Refuse a target that would lose something: a folder, a file that is not an adeptsim
    artefact, a file in the store, or (``ident`` given) an artefact of other inputs.  ``view``:
    ``target`` is a view's name in a case folder, where a damaged artefact (empty, or HDF5 that
    cannot be read) is replaced: returns why it is damaged (None: not damaged)."""
    target = Path(target)
    if in_store(target):
        raise ArtifactError(f"{target}: is inside the artefact store ({STORE}/); choose another output")
    if not target.exists() and not target.is_symlink():
        return None
    if target.is_dir():
        raise ArtifactError(f"{target}: output is a directory; give a file name with -o")
    found = peek_attrs(target)
    if found is None:
        reason = damage(target)
        if reason is not None and view:
            return reason
        hint = "move it away or pass -o FILE" if view else "move it away or choose another -o FILE"
        what = f"cannot be read ({reason})" if reason else "is not an adeptsim artefact"
        raise ArtifactError(f"{target}: exists and {what}; refusing to overwrite it: {hint}")
    if ident is not None and found["identity"] != ident and not found.get("outdated"):
        raise ArtifactError(f"{target}: holds a '{found['stage']}' artefact of other inputs (identity "
                            f"{found['identity']}); refusing to replace it: choose another -o or remove the file")
    return None


def _link_or_copy(src: Path, dst: Path) -> None:
    with atomic_path(dst) as tmp:
        try:
            os.link(src, tmp)
        except OSError:
            shutil.copy2(src, tmp)


def _adopt(path: Path, ctx: Context) -> None:
    """Keep the artefact at ``path`` in the store before its name is reused (nothing is lost)."""
    a = peek_attrs(path)
    if a is not None and not a.get("outdated"):  # an older schema's artefact is not kept
        sp = store_path(ctx.root, a["stage"], a["identity"])
        found = peek_attrs(sp)
        if found is None or found["identity"] != a["identity"]:
            ctx.forget(sp)
            _link_or_copy(path, sp)


def _same_file(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def _install(case: Case, ctx: Context) -> None:
    """Show ``ctx.views`` in the case folder, at once and under its lock: check every view's
    name (a user's file is never replaced: the folder is left as it was), remove the views of
    another case the folder showed (kept in the store), link the views, record the case."""
    folder = ctx.folder
    if not ctx.write or folder is None or not ctx.views:
        return
    chash = case.full_hash()
    with locked(folder, on_wait=lambda: ctx.say(f"waiting for another adeptsim run to finish with {folder}/")):
        ctx.installing = True
        rec = read_case_record(folder)
        same = rec is not None and rec.case_hash == chash
        shown = {n: i for n, i in rec.views.items() if (folder / n).exists()} if same else {}
        plan = []
        for target, src in ctx.views.items():
            a = ctx.peek(src)
            if a is None:
                raise ArtifactError(f"{src}: cannot read artefact")
            t = peek_attrs(target)
            if not (t is not None and t["identity"] == a["identity"] and _same_file(src, target)):
                plan.append((src, target, t, guard_target(target, view=True), a["identity"]))
            shown[target.name] = a["identity"]
        stale = []
        if not same and folder.is_dir():
            for p in sorted(folder.iterdir()):
                mine = p in ctx.views or p == ctx.output
                t = peek_attrs(p) if not mine and is_view_name(p.name) else None
                if t is None:
                    continue  # this run's view or -o file, or not a view (a user's file, a damaged one: left alone)
                if rec is None and t["case_hash"] == chash:  # a folder of an earlier adeptsim: this case's own
                    shown[p.name] = t["identity"]
                else:
                    stale.append(p)
        for p in stale:
            _adopt(p, ctx)
            p.unlink()
        if stale:
            ctx.say(f"{folder} showed another case: its views {', '.join(p.name for p in stale)} are kept "
                    f"in {ctx.root / STORE}, no longer in the folder")
        for src, target, t, reason, ident in plan:
            if reason is not None:
                how = "recomputed" if src in ctx.computed else f"linked again to {src}"
                ctx.say(f"{target} was damaged ({reason}); {how}")
            elif t is not None:
                _adopt(target, ctx)
                if t.get("outdated"):
                    ctx.say(f"{target} held an artefact of an older adeptsim; replaced by {ident}")
                elif t["identity"] != ident:
                    ctx.say(f"{target} held other inputs (kept in {ctx.root / STORE}); it now shows {ident}")
            ctx.forget(target)
            _link_or_copy(src, target)
        write_case_record(folder, case.to_yaml(), chash, shown)


def _show_upstream(stage: str, case: Case, options: dict, ctx: Context) -> None:
    """Show in the case folder every stored upstream artefact of ``stage`` (recursively)."""
    for u in upstream_of(stage, options):
        if u in ctx.explicit:
            continue
        sp = ctx.stored(u, identity(u, case))
        if sp is not None:
            ctx.views.setdefault(ctx.folder / view_name(u, case), sp)
            _show_upstream(u, case, {}, ctx)


def _all_upstream(stage: str, options: dict) -> set[str]:
    out = set()
    for u in upstream_of(stage, options):
        out |= {u} | _all_upstream(u, {})
    return out


def run_stage(stage: str, case: Case, *, root: Path = Path("outputs"), folder: Path | None = None,
              output: Path | None = None, options: dict | None = None, explicit: dict[str, Path] | None = None,
              log: Callable[[str], None] | None = None, cache: Any = None, reuse: bool = True,
              read_back: bool = True, **run_options: Any) -> Artifact:
    """Run ``stage`` for ``case`` as the CLI does: upstream from the store (computed when
    missing), the stage itself reused when its identity is stored (``reuse``), shown in the case
    folder (``folder``, default ``<root>/<name>``) or written to ``output`` only; the case
    folder changes only if the whole run succeeds (:func:`_install`).  Returns the artefact at
    the path shown, with this case (``case_yaml``, ``case_hash``); ``read_back=False`` (a
    caller that wants the JSON and the path only): as obtained, its datasets not read again."""
    options = dict(options or {})
    folder = Path(folder) if folder is not None else Path(root) / case.name
    ctx = Context(root=Path(root), folder=folder, explicit={k: Path(v) for k, v in (explicit or {}).items() if v},
                  log=log, cache=cache)
    ident = identity(stage, case, options)
    for u in sorted(_all_upstream(stage, options) & set(ctx.explicit)):
        check_artifact(ctx.explicit[u], u, case)  # an explicit upstream is always checked
    for u in sorted(_all_upstream(stage, options) - set(ctx.explicit)):  # before anything runs
        guard_target(folder / view_name(u, case), view=True)
    try:
        if output is None:
            target = folder / view_name(stage, case, options)
            guard_target(target, view=True)
            if reuse and ctx.stored(stage, ident) is not None:
                ctx.say(f"up to date: {target} (identity {ident}, same inputs)")
            art = obtain(stage, case, ctx, options, reuse=reuse, **run_options)
            ctx.views[target] = art.path
            _show_upstream(stage, case, options, ctx)
            _install(case, ctx)
            art = read_artifact(art.path, stage) if read_back else art
            return replace(art, path=target, case_hash=case.full_hash(), case_yaml=case.to_yaml())
        target = ctx.output = Path(output)
        with locked(target, on_wait=lambda: ctx.say(f"waiting for another adeptsim run writing {target}")):
            art = _run_to_file(stage, case, options, ctx, target, ident, reuse, read_back, run_options)
        _show_upstream(stage, case, options, ctx)
        _install(case, ctx)
        return art
    except Exception:
        if ctx.views and folder.is_dir() and not ctx.installing:
            ctx.say(f"{folder} left as it was (a case folder changes only when the whole run succeeds)")
        raise


def _run_to_file(stage: str, case: Case, options: dict, ctx: Context, target: Path, ident: str, reuse: bool,
                 read_back: bool, run_options: dict) -> Artifact:
    """``-o FILE`` (under FILE's lock): up to date, copied from the store, or computed into FILE."""
    guard_target(target, ident)
    shown_now = peek_attrs(target)
    stored = ctx.stored(stage, ident) if reuse else None
    art = None
    if reuse and shown_now is not None and not shown_now.get("outdated"):
        ctx.say(f"up to date: {target} (identity {ident}, same inputs)")
    elif stored is not None:
        ctx.say(f"{target}: copied from {stored} (identity {ident}, same inputs)")
        restamp_case(stored, target, case.to_yaml(), case.full_hash())
    else:
        art = _compute(stage, case, options, ctx, target, run_options)
    if read_back or art is None:
        return read_artifact(target, stage)
    shown = peek_attrs(target)
    if shown is None or shown["case_hash"] == art.case_hash:
        return replace(art, path=target)
    if shown["case_hash"] == case.full_hash():
        return replace(art, path=target, case_hash=shown["case_hash"], case_yaml=case.to_yaml())
    return replace(art, path=target, case_hash=shown["case_hash"], case_yaml=peek_case_yaml(target))


def run_for_cli(stage: str, case_file: Path, sets: list[str], output: Path | None,
                explicit: dict[str, Path] | None = None, log: Callable[[str], None] | None = None,
                root: Path = Path("outputs"), **options: Any) -> Artifact:
    """The body of a stage command: load the case (with ``--set`` overrides), run the stage
    into its case folder (``<root>/<name>``, or ``<root>/<name>-<hash>`` when the overrides
    change the case) or to ``output``; the artefact returned has the path shown."""
    case = load_case(case_file, sets)
    base = load_case(case_file) if sets else case
    run_opts = {k: options.pop(k) for k in RUN_OPTIONS if k in options}
    opts = {k: v for k, v in options.items() if v is not None and v is not False}
    return run_stage(stage, case, root=root, folder=case_folder(case, root, base), output=output,
                     options=opts, explicit=explicit, log=log, **run_opts)
