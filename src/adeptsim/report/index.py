"""Find and classify artefacts: which thesis study, path and motion law each one belongs to.

The classification reads only the resolved case stored in each artefact (``case_yaml``), never
the file name, so a report can be made over any folder of artefacts.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path


from ..artifacts import SCHEMA_VERSION, Artifact, case_data, read_artifact
from ..errors import ArtifactError
from ..variants import LAW_NAMES, LAWS, PATH_NAMES, law_label, same, path_label  # noqa: F401  (the report's names)

#: The law variants of the thesis's tables, in their order (:data:`adeptsim.variants.LAWS`).
PROFILES = tuple(LAWS)
PROFILE_NAMES = LAW_NAMES


#: The stages that read a case's ``control`` section (the closed-loop runs, docs/control.md).
CONTROL_STAGES = ("track", "loop")


def studies(case: dict, stage: str | None = None) -> tuple[str, ...]:
    """Thesis studies a case belongs to (set 2 and set 4 share the Lamé and clothoid cases).
    A robot with distal bending modes is not the thesis's model (its distal links are rigid in
    bending) and belongs to none (the FE check's runs have them).

    A case with a ``control`` section is a closed-loop run: only its artefacts of a stage that
    reads the section (:data:`CONTROL_STAGES`, ``stage``) belong to the set's study; the
    upstream artefacts shown in its case folder (path ... simulate, which do not read
    ``control``) are copies of the thesis's own runs or runs outside the thesis (a shaped law)
    and belong to none, so that the chapter-4 tables and figures never see them."""
    if case.get("control") is not None and stage not in CONTROL_STAGES:
        return ()
    if int(((case.get("robot") or {}).get("distal") or {}).get("n_bending_modes") or 0) != 0:
        return ()
    tf, m = case["profile"]["cycle_time"], case["payload"]
    p = path_label(case["path"]["blend"])
    std = case["path"]["pick"] == [-0.175, 0.325] and same(case["path"]["lift"], 0.025) and \
        same(case["path"]["traverse"], 0.35)
    if not std:
        return ()
    out = []
    if same(tf, 1.0):
        out.append("ch3")
    if same(m, 0.1) and same(tf, 0.3) and p in ("lame", "clothoid", "polar"):
        out.append("set1")
    if same(m, 6.0) and same(tf, 0.43):
        if p in ("lame", "clothoid", "polar"):
            out.append("set2")
        if p in ("lame", "clothoid", "lame_ext", "clothoid_ext"):
            out.append("set4")
    if same(m, 6.0) and same(tf, 0.215) and p in ("lame", "clothoid", "polar"):
        out.append("set3")
    return tuple(out)


@dataclass
class Entry:
    art: Artifact
    case: dict
    path: str
    law: str
    studies: tuple[str, ...]


@dataclass
class Index:
    entries: list[Entry] = field(default_factory=list)

    def by_stage(self, stage: str) -> list[Entry]:
        return [e for e in self.entries if e.art.stage == stage]

    def find(self, stage: str, study: str | None = None, path: str | None = None,
             law: str | None = None, **case_match) -> list[Entry]:
        out = []
        for e in self.by_stage(stage):
            if study is not None and study not in e.studies:
                continue
            if path is not None and e.path != path:
                continue
            if law is not None and e.law != law:
                continue
            if any(_get(e.case, k) != v for k, v in case_match.items()):
                continue
            out.append(e)
        return out

    def one(self, stage: str, **kw) -> Entry | None:
        found = self.find(stage, **kw)
        return found[-1] if found else None


def _get(d: dict, dotted: str):
    for part in dotted.split("__"):
        d = d[part]
    return d


def is_stage_artifact(path: Path) -> bool:
    """Whether ``path`` is to be read as a stage artefact: an HDF5 file with the root attributes
    of one (``schema_version``, ``identity``, ``case_yaml``, ``stage``; ``optimize.h5`` has
    them, and the report reads its trial count).  A sweep's table (``sweep.h5``) or an HDF5
    file of another program is not; a file that is not HDF5 at all, or cannot be opened,
    is left to :func:`~adeptsim.artifacts.read_artifact` to refuse (a corrupt artefact)."""
    import h5py

    try:
        if not h5py.is_hdf5(path):
            return True
        with h5py.File(path, "r") as f:
            stage = f.attrs.get("stage")
            marks = all(k in f.attrs for k in ("schema_version", "identity", "case_yaml"))
    except OSError:
        return True
    if isinstance(stage, bytes):
        stage = stage.decode(errors="replace")
    return marks and isinstance(stage, str)


def collect_artifacts(paths: list[Path], skipped: list[Path] | None = None) -> list[Path]:
    """Every ``*.h5`` under the given files/folders (sorted, deterministic), skipping hidden
    files and folders (temporary files, the artefact store ``.store/``, whose artefacts the
    case folders show) and what is not a stage artefact (:func:`is_stage_artifact`: a sweep's
    table, another program's file), which is appended to ``skipped``."""
    files: list[Path] = []
    for p in paths:
        p = Path(p)
        if p.is_dir():
            files.extend(sorted(q for q in p.rglob("*.h5")
                                if not any(part.startswith(".") for part in q.relative_to(p).parts)))
        elif p.exists():
            files.append(p)
        else:
            raise ArtifactError(f"{p}: no such file or folder")
    kept = [f for f in files if is_stage_artifact(f)]
    if skipped is not None:
        skipped.extend(f for f in files if f not in kept)
    if not kept:
        raise ArtifactError(f"{', '.join(map(str, paths))}: no artefacts (*.h5) found"
                            + (f" (skipped {len(files)} that are not stage artefacts)" if files else ""))
    return kept


def skipped_note(paths: list[Path]) -> str | None:
    """The note a command prints on stderr for the files among ``paths`` that are not stage
    artefacts and are skipped (None if there are none)."""
    skipped: list[Path] = []
    try:
        collect_artifacts(paths, skipped)
    except ArtifactError:
        pass  # the command itself reports it
    if not skipped:
        return None
    shown = ", ".join(map(str, skipped[:5])) + (f" and {len(skipped) - 5} more" if len(skipped) > 5 else "")
    if len(skipped) == 1:
        return f"skipped 1 file that is not a stage artefact: {shown}"
    return f"skipped {len(skipped)} files that are not stage artefacts: {shown}"


def build_index(paths: list[Path], *, stages: tuple[str, ...] | None = None) -> Index:
    """Read and classify every artefact; refuse foreign files and other schema versions."""
    idx = Index()
    versions = set()
    for f in collect_artifacts(paths):
        art = read_artifact(f)  # raises on corrupt / foreign / other schema version
        versions.add(art.schema_version)
        if stages is not None and art.stage not in stages:
            continue
        case = case_data(art.case_yaml)
        idx.entries.append(Entry(art, case, path_label(case["path"]["blend"]),
                                 law_label(case["profile"]), studies(case, art.stage)))
    if versions - {SCHEMA_VERSION}:
        raise ArtifactError(f"artefacts of schema versions {sorted(versions)}; re-run them with this adeptsim")
    return idx


def sim_settings(e: Entry) -> tuple:
    """The simulation settings of an entry's case: hold time [s], damping ratio, settle band [m]."""
    s = e.case["simulation"]
    return float(s["hold_time"]), float(s["damping_ratio"]), float(s["settle_band"])
