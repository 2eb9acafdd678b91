"""Find and classify artefacts: which thesis study, path and motion law each one belongs to.

The classification reads only the resolved case stored in each artefact (``case_yaml``), never
the file name, so a report can be made over any folder of artefacts.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path


from ..artifacts import SCHEMA_VERSION, Artifact, case_data, read_artifact
from ..errors import ArtifactError

PROFILES = ("poly7", "bangbang", "trapezoid_1_4", "trapezoid_1_8")
PROFILE_NAMES = {"poly7": "7th-degree polynomial", "bangbang": "bang-bang",
                 "trapezoid_1_4": "1/4 trapezoid", "trapezoid_1_8": "1/8 trapezoid"}
PATH_NAMES = {"lame": "Lamé", "clothoid": "clothoid", "polar": "polar", "lame_ext": "Lamé ext",
              "clothoid_ext": "clothoid ext"}


def _close(a: float, b: float, tol: float = 1e-9) -> bool:
    return abs(float(a) - float(b)) <= tol


def path_label(blend: dict) -> str:
    """Thesis label of a blend: lame/clothoid/polar for d = e = 25 mm; lame_ext (e = 175 mm,
    section 4.4), clothoid_ext (e = 44 mm), lame_ext_3_1 (e = 44.5 mm, Table 3.1)."""
    t, d, e = blend["type"], blend["d"], blend["e"]
    if t == "lame" and not _close(blend.get("degree", 3.0), 3.0):
        return f"lame_m{blend['degree']:g}_d{d * 1e3:g}_e{e * 1e3:g}"
    if _close(d, 0.025) and _close(e, 0.025) and t in ("lame", "clothoid", "polar"):
        return t
    if _close(d, 0.025):
        if t == "lame" and _close(e, 0.175):
            return "lame_ext"
        if t == "lame" and _close(e, 0.0445):
            return "lame_ext_3_1"
        if t == "clothoid" and _close(e, 0.044):
            return "clothoid_ext"
    if t == "sharp":
        return "sharp"
    return f"{t}_d{d * 1e3:g}_e{e * 1e3:g}"


def law_label(profile: dict) -> str:
    law = profile["law"]
    if law == "trapezoid":
        tau = profile.get("accel_fraction") or 0.25
        if _close(tau, 0.25):
            return "trapezoid_1_4"
        if _close(tau, 0.125):
            return "trapezoid_1_8"
        return f"trapezoid_{tau:g}"
    return law


def studies(case: dict) -> tuple[str, ...]:
    """Thesis studies a case belongs to (set 2 and set 4 share the Lamé and clothoid cases).
    A robot with distal bending modes is not the thesis's model (its distal links are rigid in
    bending) and belongs to none (the FE check's runs have them)."""
    if int(((case.get("robot") or {}).get("distal") or {}).get("n_bending_modes") or 0) != 0:
        return ()
    tf, m = case["profile"]["cycle_time"], case["payload"]
    p = path_label(case["path"]["blend"])
    std = case["path"]["pick"] == [-0.175, 0.325] and _close(case["path"]["lift"], 0.025) and \
        _close(case["path"]["traverse"], 0.35)
    if not std:
        return ()
    out = []
    if _close(tf, 1.0):
        out.append("ch3")
    if _close(m, 0.1) and _close(tf, 0.3) and p in ("lame", "clothoid", "polar"):
        out.append("set1")
    if _close(m, 6.0) and _close(tf, 0.43):
        if p in ("lame", "clothoid", "polar"):
            out.append("set2")
        if p in ("lame", "clothoid", "lame_ext", "clothoid_ext"):
            out.append("set4")
    if _close(m, 6.0) and _close(tf, 0.215) and p in ("lame", "clothoid", "polar"):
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


def collect_artifacts(paths: list[Path]) -> list[Path]:
    """Every ``*.h5`` under the given files/folders (sorted, deterministic), skipping hidden
    files and folders (temporary files, the artefact store ``.store/``, whose artefacts the
    case folders show)."""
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
    if not files:
        raise ArtifactError(f"{', '.join(map(str, paths))}: no artefacts (*.h5) found")
    return files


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
                                 law_label(case["profile"]), studies(case)))
    if versions - {SCHEMA_VERSION}:
        raise ArtifactError(f"artefacts of schema versions {sorted(versions)}; re-run them with this adeptsim")
    return idx
