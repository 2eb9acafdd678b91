"""Stage registry and the artefact bookkeeping that chains stages.

A stage is a plain function ``run(case, upstream, **options) -> StageResult`` plus the case
sections it depends on and the upstream stages it reads.  :func:`run_stage` finds each
upstream artefact at its default location, re-runs it when missing or stale (its input hash,
a hash of the case sections the stage depends on, differs from the case's) and writes the
requested stage's artefact atomically.  Adding a stage is one module and one ``register``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from .artifacts import Artifact, StageResult, peek_input_hash, read_artifact, write_artifact
from .errors import ArtifactError
from .spec import Case, override_tag

StageFn = Callable[..., StageResult]


@dataclass(frozen=True)
class Stage:
    name: str
    sections: tuple[str, ...]
    upstream: tuple[str, ...]
    run: StageFn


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


def register(name: str, sections: tuple[str, ...], upstream: tuple[str, ...] = ()):
    """Decorator registering ``fn`` as stage ``name``."""

    def deco(fn: StageFn) -> StageFn:
        STAGES[name] = Stage(name, sections, upstream, fn)
        return fn

    return deco


def input_hash(case: Case, stage: str) -> str:
    return case.section_hash(STAGES[stage].sections)


def output_dir(case: Case, overrides: list[str] | None, root: Path = Path("outputs")) -> Path:
    """``outputs/<name>`` or, with overrides, ``outputs/<name>-<8-hex hash of the overrides>``."""
    name = case.name if not overrides else f"{case.name}-{override_tag(overrides)}"
    return Path(root) / name


def default_artifact(out_dir: Path, stage: str) -> Path:
    return Path(out_dir) / f"{stage}.h5"


def check_artifact(path: Path, stage: str, case: Case) -> Artifact:
    """Read an artefact given explicitly and refuse it if it was made from other inputs."""
    art = read_artifact(path, stage)
    expected = input_hash(case, stage)
    if art.input_hash != expected:
        secs = ", ".join(STAGES[stage].sections)
        raise ArtifactError(
            f"{path}: this '{stage}' artefact was made from a different case "
            f"(sections {secs}: hash {art.input_hash}, this case needs {expected}); "
            f"re-run `adeptsim {stage}` for this case or drop the option"
        )
    return art


def ensure(stage: str, case: Case, out_dir: Path, explicit: dict[str, Path] | None = None,
           log: Callable[[str], None] | None = None) -> Artifact:
    """Return a fresh artefact of ``stage`` for ``case``, (re)making it and its upstream as needed."""
    explicit = explicit or {}
    if stage in explicit:
        return check_artifact(explicit[stage], stage, case)
    target = default_artifact(out_dir, stage)
    if peek_input_hash(target, stage) == input_hash(case, stage):
        try:
            art = read_artifact(target, stage)
            ups = {u: input_hash(case, u) for u in STAGES[stage].upstream}
            if all(art.upstream.get(u) == h for u, h in ups.items()):
                return art
        except ArtifactError:
            pass
    if log:
        log(f"running upstream stage '{stage}' -> {target}")
    return produce(stage, case, target, out_dir, explicit, log=log)


def produce(stage: str, case: Case, target: Path, out_dir: Path,
            explicit: dict[str, Path] | None = None, log: Callable[[str], None] | None = None,
            extra_upstream: dict[str, Artifact] | None = None, **options: Any) -> Artifact:
    """Run ``stage`` (after its upstream) and write its artefact to ``target``.

    ``extra_upstream`` adds artefacts that an option of the stage reads (e.g. ``modal --along``
    reads the ``ik`` artefact); they are recorded in ``upstream_hashes`` like the others."""
    st = STAGES[stage]
    upstream = {u: ensure(u, case, out_dir, explicit, log) for u in st.upstream}
    upstream.update(extra_upstream or {})
    result = st.run(case, upstream, **options)
    path = write_artifact(
        target,
        stage=stage,
        case_yaml=case.to_yaml(),
        case_hash=case.full_hash(),
        input_hash=input_hash(case, stage),
        upstream={u: a.input_hash for u, a in upstream.items()},
        result=result,
    )
    return read_artifact(path, stage)
