"""HDF5 artefacts exchanged between stages (layout in ``docs/artifacts.md``).

One file per stage.  Root attributes record provenance (version, stage, schema version, the
resolved case as YAML, its hashes, the upstream artefacts' hashes); every dataset carries a
``units`` attribute; scalar results live in the ``summary`` group.  Writes are atomic: the
file is written under a temporary name in the target folder and renamed into place, so an
interrupted or failed stage never leaves a partial file.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from . import __version__
from .atomic import atomic_path, write_text
from .canonical import jsonable
from .errors import ArtifactError

#: Version of the artefact layout; an artefact of another version is not read, and one of an
#: older version is replaced when its stage runs again.  2: the root attribute ``identity``
#: (was ``input_hash``), ``ik`` holds ``motion/*``, ``path`` its ``path_params``.
SCHEMA_VERSION = 2

#: Folder of the content-addressed store under the output root (``adeptsim.pipeline.STORE``).
STORE_FOLDER = ".store"


@dataclass
class Quantity:
    """An array (or scalar) with its unit."""

    value: Any
    units: str
    description: str = ""


@dataclass
class StageResult:
    """What a stage computes: datasets (name -> Quantity, '/' makes groups), summary scalars and
    the ``--json`` object (plain JSON-able dict)."""

    datasets: dict[str, Quantity] = field(default_factory=dict)
    summary: dict[str, Quantity] = field(default_factory=dict)
    json: dict[str, Any] = field(default_factory=dict)
    attrs: dict[str, Any] = field(default_factory=dict)


@dataclass
class Artifact:
    """An artefact read back from disk (datasets loaded into memory)."""

    path: Path | None
    stage: str
    schema_version: int
    identity: str
    case_hash: str
    case_yaml: str
    upstream: dict[str, str]
    datasets: dict[str, np.ndarray]
    units: dict[str, str]
    summary: dict[str, Any]
    json: dict[str, Any]
    attrs: dict[str, Any]
    #: the resolved options that changed the result (part of the identity)
    options: dict[str, Any] = field(default_factory=dict)
    #: for an artefact kept in memory (``path`` None): the result, to write it later
    result: StageResult | None = field(default=None, repr=False, compare=False)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.datasets[name]


def h5_image(fill) -> bytes:
    """The bytes of an HDF5 file made in memory by ``fill(h5py.File)``: written to disk with a
    plain write, a full disk is an ordinary OSError, never a failure inside HDF5."""
    import uuid

    # HDF5's core driver without a backing store: the name is only a key, nothing touches disk
    with h5py.File(f"adeptsim-image-{uuid.uuid4().hex}.h5", "w", driver="core", backing_store=False,
                   track_order=True) as f:
        fill(f)
        f.flush()
        return f.id.get_file_image()


def write_h5(
    path: Path,
    *,
    stage: str,
    case_yaml: str,
    case_hash: str,
    identity: str,
    upstream: dict[str, str],
    result: StageResult,
    options: dict[str, Any] | None = None,
) -> None:
    """Write ``result`` to ``path`` in place (a temporary file: :func:`write_artifact` and the
    store publish it).  The file is made in memory and written with one plain write
    (:func:`h5_image`), so a full disk or a file-size limit is an ``OSError`` of that write,
    never a failed write inside HDF5 (whose clean-up of the file it could not close can crash
    the process at exit)."""

    def fill(f) -> None:
        f.attrs["adeptsim_version"] = __version__
        f.attrs["stage"] = stage
        f.attrs["schema_version"] = SCHEMA_VERSION
        f.attrs["case_yaml"] = case_yaml
        f.attrs["case_hash"] = case_hash
        f.attrs["identity"] = identity
        f.attrs["upstream_hashes"] = json.dumps(upstream, sort_keys=True)
        f.attrs["options"] = json.dumps(jsonable(options or {}), sort_keys=True, allow_nan=False)
        f.attrs["json"] = json.dumps(jsonable(result.json), allow_nan=False)
        for k, v in result.attrs.items():
            f.attrs[k] = v if not isinstance(v, (dict, list)) else json.dumps(v)
        for name, q in result.datasets.items():
            ds = f.create_dataset(name, data=np.asarray(q.value))
            ds.attrs["units"] = q.units
            if q.description:
                ds.attrs["description"] = q.description
        grp = f.require_group("summary")
        for name, q in result.summary.items():
            ds = grp.create_dataset(name, data=np.asarray(q.value))
            ds.attrs["units"] = q.units
            if q.description:
                ds.attrs["description"] = q.description
        # every dataset's units once more in one root attribute: a reader then needs no
        # attribute read per dataset (the per-dataset ones stay for HDF5 browsers)
        units = {name: q.units for name, q in result.datasets.items()}
        units.update({f"summary/{name}": q.units for name, q in result.summary.items()})
        f.attrs["units_json"] = json.dumps(units, sort_keys=True)

    image = h5_image(fill)
    with open(path, "wb") as fh:
        fh.write(image)


def write_artifact(target: Path, **fields: Any) -> Path:
    """Write an artefact (the keywords of :func:`write_h5`) atomically to ``target``
    (temporary file + rename; a refused write raises :class:`~adeptsim.atomic.WriteError`)."""
    target = Path(target)
    with atomic_path(target) as tmp:
        write_h5(tmp, **fields)
    return target


def read_artifact(path: Path, stage: str | None = None) -> Artifact:
    """Read an artefact; check that it is an adeptsim artefact of ``stage`` and this schema."""
    path = Path(path)
    if not path.is_file():
        raise ArtifactError(f"{path}: artefact not found")
    if not h5py.is_hdf5(path):
        raise ArtifactError(f"{path}: not an HDF5 file (corrupt or wrong file)")
    try:
        with h5py.File(path, "r") as f:
            attrs = dict(f.attrs)
            for key in ("stage", "schema_version", "identity", "case_yaml"):
                if key not in attrs:
                    raise ArtifactError(f"{path}: not an adeptsim artefact (root attribute '{key}' missing)")
            if stage is not None and attrs["stage"] != stage:
                raise ArtifactError(
                    f"{path}: artefact of stage '{attrs['stage']}', expected a '{stage}' artefact"
                )
            if int(attrs["schema_version"]) != SCHEMA_VERSION:
                raise ArtifactError(
                    f"{path}: artefact schema version {int(attrs['schema_version'])}, "
                    f"this adeptsim reads version {SCHEMA_VERSION}; re-run the stage"
                )
            datasets: dict[str, np.ndarray] = {}
            summary: dict[str, Any] = {}
            stored_units = json.loads(attrs["units_json"]) if "units_json" in attrs else None
            units: dict[str, str] = {}

            def visit(name: str, obj) -> None:
                if isinstance(obj, h5py.Dataset):
                    val = obj[()]
                    if name.startswith("summary/"):
                        summary[name[len("summary/"):]] = val
                    else:
                        datasets[name] = val
                    units[name] = (str(stored_units.get(name, "")) if stored_units is not None
                                   else str(obj.attrs.get("units", "")))

            f.visititems(visit)
    except ArtifactError:
        raise
    except (OSError, KeyError, ValueError) as exc:
        raise ArtifactError(f"{path}: cannot read artefact ({exc})") from None
    known = {"adeptsim_version", "stage", "schema_version", "case_yaml", "case_hash",
             "identity", "upstream_hashes", "json", "options", "units_json"}
    shown = shown_case(path, str(attrs["identity"]))
    return Artifact(
        path=path,
        stage=str(attrs["stage"]),
        schema_version=int(attrs["schema_version"]),
        identity=str(attrs["identity"]),
        case_hash=shown[1] if shown else str(attrs.get("case_hash", "")),
        case_yaml=shown[0] if shown else str(attrs["case_yaml"]),
        upstream=json.loads(attrs.get("upstream_hashes", "{}")),
        datasets=datasets,
        units=units,
        summary=summary,
        json=json.loads(attrs.get("json", "{}")),
        attrs={k: v for k, v in attrs.items() if k not in known},
        options=json.loads(attrs.get("options", "{}")),
    )


def memory_artifact(*, stage: str, case_yaml: str, case_hash: str, identity: str, upstream: dict[str, str],
                    result: StageResult, options: dict[str, Any] | None = None) -> Artifact:
    """The artefact ``write_artifact`` would write, kept in memory (``path`` None): the same
    arrays, summary and JSON (non-finite -> None) as reading the file back."""
    def arr(q: Quantity) -> np.ndarray:
        return np.asarray(q.value)

    return Artifact(
        path=None, stage=stage, schema_version=SCHEMA_VERSION, identity=identity, case_hash=case_hash,
        case_yaml=case_yaml, upstream=dict(upstream),
        datasets={k: arr(q) for k, q in result.datasets.items()},
        units={**{k: q.units for k, q in result.datasets.items()},
               **{f"summary/{k}": q.units for k, q in result.summary.items()}},
        summary={k: arr(q) for k, q in result.summary.items()},
        json=json.loads(json.dumps(jsonable(result.json), allow_nan=False)),
        attrs=dict(result.attrs), options=jsonable(options or {}), result=result,
    )


def restamp_case(src: Path, target: Path, case_yaml: str, case_hash: str) -> Path:
    """Copy the artefact ``src`` to ``target`` (atomically) with the case provenance of another
    case that has the same identity (same inputs to this stage, other keys elsewhere).  The
    copy is made in memory and written with one plain write, as every HDF5 file here
    (:func:`h5_image`)."""
    import io

    target = Path(target)
    image = io.BytesIO(Path(src).read_bytes())
    with h5py.File(image, "r+") as f:
        f.attrs["case_yaml"] = case_yaml
        f.attrs["case_hash"] = case_hash
    with atomic_path(target) as tmp:
        tmp.write_bytes(image.getvalue())
    return target


def _peek_stage_attrs(path: Path, stage: str, *names: str) -> tuple[str, ...] | None:
    """Root attributes ``names`` of an existing artefact of ``stage`` and this schema (read
    without loading its datasets), or None when ``path`` is missing or not such an artefact."""
    try:
        with h5py.File(path, "r") as f:
            if f.attrs.get("stage") != stage or int(f.attrs.get("schema_version", -1)) != SCHEMA_VERSION:
                return None
            return tuple(str(f.attrs[n]) for n in names)
    except (OSError, KeyError, ValueError, TypeError):
        return None


def peek_identity(path: Path, stage: str) -> str | None:
    """The input hash of an existing artefact of ``stage``, or None if missing/unreadable."""
    found = _peek_stage_attrs(path, stage, "identity")
    return found[0] if found else None


def peek_attrs(path: Path) -> dict[str, str] | None:
    """``stage``, ``identity`` and ``case_hash`` of an existing artefact of this schema (read
    without loading its datasets), or None when ``path`` is missing or not such an artefact.
    An artefact of an older schema gives its stage, an empty identity and ``outdated``."""
    try:
        if not Path(path).is_file():
            return None
        with h5py.File(path, "r") as f:
            if "stage" not in f.attrs or "schema_version" not in f.attrs:
                return None
            version = int(f.attrs["schema_version"])
            if version > SCHEMA_VERSION:  # a newer adeptsim's: not ours to read or replace
                return None
            if version < SCHEMA_VERSION:  # an older adeptsim's: outdated, its stage replaces it
                return {"stage": str(f.attrs["stage"]), "identity": "", "case_hash": "", "outdated": "1"}
            return {k: str(f.attrs.get(k, "")) for k in ("stage", "identity", "case_hash")}
    except (OSError, KeyError, ValueError, TypeError):
        return None


def peek_result(path: Path, stage: str) -> tuple[str, dict] | None:
    """``(identity, json)`` of an existing artefact of ``stage`` and this schema (its identity
    and the metrics its stage printed, read without loading its datasets), or None when
    ``path`` is missing or not such an artefact."""
    found = _peek_stage_attrs(path, stage, "identity", "json")
    if found is None:
        return None
    try:
        return found[0], json.loads(found[1])
    except ValueError:
        return None


def peek_case_yaml(path: Path) -> str:
    """The case of an artefact (its ``case_yaml``, or that of the case folder that shows it:
    :func:`shown_case`), read without loading its datasets."""
    with h5py.File(path, "r") as f:
        yaml_text, ident = str(f.attrs["case_yaml"]), str(f.attrs.get("identity", ""))
    shown = shown_case(path, ident)
    return shown[0] if shown else yaml_text


# ---- the case of a case folder ------------------------------------------------------------------

#: The file of a case folder that records its case: the resolved case as YAML (a case file:
#: ``adeptsim simulate outputs/set1/case.yaml`` runs it again) after a header of comments that
#: name its ``case_hash`` and the views it shows (file name -> identity).
CASE_RECORD = "case.yaml"
_HEADER = "# adeptsim case folder: the resolved case of the views listed below (hard links to the store)\n"


@dataclass
class CaseRecord:
    case_hash: str
    case_yaml: str
    views: dict[str, str]


def write_case_record(folder: Path, case_yaml: str, case_hash: str, views: dict[str, str]) -> Path:
    """Record (atomically) the case a folder shows and its views (file name -> identity)."""
    text = (_HEADER + f"# case_hash: {case_hash}\n# views: {json.dumps(dict(sorted(views.items())))}\n"
            + case_yaml)
    return write_text(Path(folder) / CASE_RECORD, text)


def read_case_record(folder: Path) -> CaseRecord | None:
    """The :data:`CASE_RECORD` of ``folder``, or None (none, or not one adeptsim wrote)."""
    try:
        text = (Path(folder) / CASE_RECORD).read_text()
    except (OSError, UnicodeDecodeError):
        return None
    head, _, rest = text.partition("\n")
    h_hash, _, rest = rest.partition("\n")
    h_views, _, body = rest.partition("\n")
    if head + "\n" != _HEADER or not h_hash.startswith("# case_hash: ") or not h_views.startswith("# views: "):
        return None
    try:
        views = json.loads(h_views[len("# views: "):])
    except ValueError:
        return None
    return CaseRecord(case_hash=h_hash[len("# case_hash: "):], case_yaml=body, views=views)


def shown_case(path: Path, identity: str) -> tuple[str, str] | None:
    """``(case_yaml, case_hash)`` of the case folder that shows the artefact at ``path`` (a view
    its record lists with this identity), or None (a stored file, a file given with ``-o``):
    a view is a hard link to the store, whose file may have been made for another case with
    the same inputs to this stage."""
    path = Path(path)
    if STORE_FOLDER in path.parts:
        return None
    rec = read_case_record(path.parent)
    if rec is None or rec.views.get(path.name) != identity:
        return None
    return rec.case_yaml, rec.case_hash


# ---- damaged artefacts ---------------------------------------------------------------------------

HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"


def damage(path: Path) -> str | None:
    """Why the file at ``path`` is a damaged artefact, or None (missing, readable, or not HDF5).

    Damaged: empty, or it begins with the HDF5 signature and HDF5 cannot open it or read its
    root attributes (a truncated or half-overwritten file).  A caller decides whether the
    file's place (the store, a view's name in a case folder) makes it an adeptsim artefact."""
    path = Path(path)
    try:
        if not path.is_file():
            return None
        size = path.stat().st_size
        if size == 0:
            return "empty file"
        with open(path, "rb") as fh:
            if fh.read(len(HDF5_SIGNATURE)) != HDF5_SIGNATURE:
                return None
    except OSError:
        return None
    try:
        with h5py.File(path, "r") as f:
            dict(f.attrs)
    except Exception as exc:  # noqa: BLE001 (any failure to read it is damage)
        text = " ".join(str(exc).split())
        m = re.search(r"truncated file: eof = (\d+).*stored_eof = (\d+)", text)
        if m:
            return f"truncated: {m.group(1)} of {m.group(2)} bytes"
        inner = re.search(r"\(([^()]*)\)", text)
        return f"unreadable HDF5: {(inner.group(1) if inner else text)[:80]}"
    return None


def case_data(case_yaml: str) -> dict:
    """The case stored in an artefact (``Artifact.case_yaml``) as a dict, parsed with libyaml
    where PyYAML has it (fourteen times faster than the pure-Python loader; the report reads
    hundreds of artefacts)."""
    import yaml

    return yaml.load(case_yaml, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader)) or {}
