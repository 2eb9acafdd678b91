"""Artefact identity and the layout of the output folder (``docs/artifacts.md``).

A stage (:mod:`adeptsim.stages.registry`) is a plain function ``run(case, upstream, **options)
-> StageResult`` plus the case sections it reads, the upstream stages it reads and a function
that names the options which change its result.  The **identity** of a stage's artefact is
the hash of everything it reads: its case sections, its result-changing options and the
identities of its upstream artefacts.
Equal identities are one artefact: it is computed once, kept in the content-addressed store
``<root>/.store/<stage>/<identity>.h5`` and shown in the case folder ``<root>/<case>/`` under a
readable name (a hard link to the stored file; the folder's ``case.yaml`` names its case).
A stage is reused wherever its identity is unchanged: a ``--set`` of a key a stage does not
read reuses that stage's artefact.  Adding a stage is one module and one ``register``.
"""

from __future__ import annotations

from pathlib import Path

from .artifacts import SCHEMA_VERSION, STORE_FOLDER
from .canonical import digest, jsonable
from .spec import Case
from .stages.registry import RUN_OPTIONS, STAGES, Stage  # noqa: F401  (the registry this module reads)

#: Folder of the content-addressed store under the output root.
STORE = STORE_FOLDER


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
    STAGES[stage]  # an unknown stage: KeyError, as before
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


def is_view_name(name: str) -> bool:
    """Whether ``name`` is the name of a view in a case folder (:func:`view_name`)."""
    return name.endswith(".h5") and any(name == f"{st}.h5" or name.startswith(f"{st}-") for st in STAGES)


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
