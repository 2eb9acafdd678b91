"""The artefact store's views: hard links to the store, also where a case shares a stored
artefact made for another case (the folder's ``case.yaml`` names its case); ``read_back=False``
returns what reading the view back returns."""

from __future__ import annotations

import os
from pathlib import Path

import h5py
import numpy as np

from adeptsim import pipeline, store
from adeptsim.artifacts import read_artifact
from adeptsim.spec import load_case
from adeptsim.study.evaluate import clear_cache, evaluate, resolve_case

SET2 = "cases/thesis/set2.yaml"


def _views(root: Path, stage: str) -> list[Path]:
    return sorted(p for p in root.glob(f"*/{stage}.h5") if not p.parent.name.startswith("."))


def test_cases_that_share_an_artefact_link_it(workdir):
    """Two payloads: ik reads no payload (Table of docs/artifacts.md), so both cases have one
    ik artefact.  Both case folders show the stored file itself (one inode, no bytes copied)
    for ik and its upstream; each
    folder's ``case.yaml`` gives the view read there its own case (same identity and datasets)."""
    clear_cache()
    root = workdir / "outputs"
    a = evaluate(SET2, overrides=["payload=0.5"], stage="ik", write=True, out_root=root)
    b = evaluate(SET2, overrides=["payload=1.5"], stage="ik", write=True, out_root=root)
    assert a["artifact"] != b["artifact"]
    assert {k: v for k, v in a.items() if k != "artifact"} == {k: v for k, v in b.items() if k != "artifact"}
    case_a, _ = resolve_case(SET2, ["payload=0.5"])
    case_b, _ = resolve_case(SET2, ["payload=1.5"])
    ident = pipeline.identity("ik", case_b)
    stored = root / ".store" / "ik" / f"{ident}.h5"
    for stage in ("path", "profile", "ik"):
        views = _views(root, stage)
        assert len(views) == 2
        sp = root / ".store" / stage / f"{pipeline.identity(stage, case_b)}.h5"
        assert all(os.path.samefile(v, sp) for v in views)
    with h5py.File(b["artifact"]) as f:
        assert f.attrs["identity"] == ident
        assert f.attrs["case_hash"] == case_a.full_hash()  # the file: made for the first case
    ra, rb = read_artifact(a["artifact"]), read_artifact(b["artifact"])
    assert (ra.case_hash, rb.case_hash) == (case_a.full_hash(), case_b.full_hash())  # read: each folder's case
    assert load_case_text(rb.case_yaml).payload == 1.5
    assert ra.datasets.keys() == rb.datasets.keys()
    assert all(np.array_equal(ra[k], rb[k]) for k in ra.datasets)
    n_files = len(list(root.rglob("*.h5")))
    assert stored.stat().st_nlink == 3  # the store, case a and case b
    assert n_files == 9  # 3 stored, 6 views


def load_case_text(text: str):
    import yaml

    from adeptsim.spec import Case

    return Case.model_validate(yaml.safe_load(text))


def test_linked_views_survive_removing_the_store(workdir):
    """A link is the artefact itself: `rm -rf outputs/.store` (docs/artifacts.md, after an
    upgrade) leaves every case folder readable."""
    import shutil

    clear_cache()
    root = workdir / "outputs"
    res = [evaluate(SET2, overrides=[f"payload={m}"], stage="ik", write=True, out_root=root)
           for m in (0.5, 1.5)]
    shutil.rmtree(root / ".store")
    for r in res:
        art = read_artifact(r["artifact"], "ik")
        assert art.json["min_transmission"] == r["min_transmission"]


def test_read_back_false_returns_what_reading_the_view_returns(workdir):
    case = load_case(SET2, ["payload=0.7"])
    base = load_case(SET2)
    for read_back in (True, False, False):  # computed, then up to date
        art = store.run_stage("ik", case, root=workdir / "outputs",
                                 folder=pipeline.case_folder(case, workdir / "outputs", base), read_back=read_back)
        ref = read_artifact(art.path, "ik")
        assert art.path == ref.path and art.json == ref.json and art.identity == ref.identity
        assert art.case_hash == ref.case_hash and art.case_yaml == ref.case_yaml
        assert all(np.array_equal(art[k], ref[k]) for k in ref.datasets)


def test_a_store_file_is_created_only_if_absent(workdir):
    """First writer wins (two sweep workers computing one upstream at once): writing an
    identity that is already stored keeps the stored file (the views linked to it stay one
    file with those linked next); a stale file of other inputs under that name is replaced."""
    from adeptsim import store

    case = load_case(SET2)
    mem = store.obtain("path", case, store.Context(write=False))
    dest = workdir / "outputs" / ".store" / "path" / f"{mem.identity}.h5"
    first = store._write("path", mem, dest)
    ino = dest.stat().st_ino
    again = store._write("path", mem, dest)  # the other worker, a moment later
    assert again.path == first.path == dest and dest.stat().st_ino == ino
    assert not [p for p in dest.parent.iterdir() if p != dest]  # no temporary left
    forced = store._write("path", mem, dest, keep_existing=False)  # a recompute asked for
    assert forced.path == dest and dest.stat().st_ino != ino
    other = store.obtain("path", load_case(SET2, ["path.lift=0.03"]), store.Context(write=False))
    stale = dest.with_name("stale.h5")
    store._write("path", other, stale)
    os.replace(stale, dest)  # a file of other inputs under this identity's name
    store._write("path", mem, dest)
    assert read_artifact(dest, "path").identity == mem.identity
