"""The store and the case folders (issue 22): a failed run leaves its case folder as it was and a
folder shows one case; a damaged artefact is recomputed, a user's file never replaced; a write
the file system refuses is one line; case folders link their upstream artefacts (one file per
identity) and record their case once, in ``case.yaml``.  Concurrent runs, and a test session
that writes into the clone: tests/test_i22_store_slow.py."""

from __future__ import annotations

import os
import resource
from pathlib import Path

import h5py
import pytest

from adeptsim import pipeline
from adeptsim.artifacts import read_artifact
from adeptsim.spec import load_case
from cli_helpers import failed_cleanly, run

SET1 = "cases/thesis/set1.yaml"
SET2 = "cases/thesis/set2.yaml"
FAST = ["--set", "sampling.rate=2000"]


@pytest.fixture
def fast(workdir):
    """``workdir`` with set 1 sampled at 2 kHz in its case file (its folder: outputs/set1)."""
    Path(SET1).write_text(Path(SET1).read_text().replace("rate: 20000.0", "rate: 2000.0"))
    return workdir


def _ids(folder: Path) -> dict[str, tuple[str, int]]:
    """name -> (identity, inode) of the views in ``folder``."""
    out = {}
    for p in sorted(folder.glob("*.h5")):
        with h5py.File(p) as f:
            out[p.name] = (str(f.attrs["identity"]), p.stat().st_ino)
    return out


def _one_case(folder: Path, *cases) -> object:
    """The case (one of ``cases``) whose artefacts every view of ``folder`` is, read as the
    reports read them; fails when the folder mixes cases."""
    views = sorted(folder.glob("*.h5"))
    for case in cases:
        if all(read_artifact(v).identity == pipeline.identity(v.stem, case) for v in views):
            assert all(read_artifact(v).case_hash == case.full_hash() for v in views)
            return case
    raise AssertionError(f"{folder} mixes cases: {[(v.name, read_artifact(v).identity) for v in views]}")


# ---- a failed run, an edited case --------------------------------------------------------------


def test_a_failed_run_leaves_the_case_folder_as_it_was(fast, runner):
    """The pick moved out of the workspace: path and profile succeed, ik fails.  The folder
    still shows the previous run whole (no new path and profile beside the old ik); the new
    path and profile are in the store for the next run."""
    assert run(runner, "ik", SET1).exit_code == 0
    folder = fast / "outputs" / "set1"
    before = _ids(folder)
    Path(SET1).write_text(Path(SET1).read_text().replace("pick: [-0.175, 0.325]", "pick: [-0.175, 0.6]"))
    res = run(runner, "ik", SET1)
    failed_cleanly(res, "outside the workspace")
    assert _ids(folder) == before
    assert "outputs/set1 left as it was" in res.stderr
    edited = load_case(SET1)
    assert (fast / "outputs" / ".store" / "profile" / f"{pipeline.identity('profile', edited)}.h5").is_file()


def test_a_folder_that_showed_another_case_shows_only_this_one(fast, runner):
    """The case edited (another pick that works), then only ``path`` run: the folder does not
    keep the old profile and ik beside the new path; they stay in the store (nothing lost) and
    a log line says so."""
    assert run(runner, "ik", SET1).exit_code == 0
    old = load_case(SET1)
    Path(SET1).write_text(Path(SET1).read_text().replace("pick: [-0.175, 0.325]", "pick: [-0.15, 0.3]"))
    res = run(runner, "path", SET1)
    assert res.exit_code == 0, res.stderr
    folder = fast / "outputs" / "set1"
    assert sorted(p.name for p in folder.glob("*.h5")) == ["path.h5"]
    assert "showed another case" in res.stderr and "kept in outputs/.store" in res.stderr
    assert _one_case(folder, load_case(SET1))
    store = fast / "outputs" / ".store"
    for stage in ("path", "profile", "ik"):
        assert read_artifact(store / stage / f"{pipeline.identity(stage, old)}.h5", stage)
    from adeptsim.artifacts import read_case_record

    rec = read_case_record(folder)
    assert rec is not None and rec.case_hash == load_case(SET1).full_hash()
    assert load_case(folder / "case.yaml").full_hash() == rec.case_hash  # case.yaml is the case, runnable


# ---- damaged artefacts, users' files ------------------------------------------------------------


@pytest.mark.parametrize("size", [100, 0])
def test_a_damaged_view_is_recomputed_with_a_note(fast, runner, size):
    """``truncate -s 100 outputs/set1/ik.h5`` (a hard link: the stored file is damaged too), or
    an empty file: the next run recomputes ik and says so in one line."""
    assert run(runner, "ik", SET1).exit_code == 0
    view = fast / "outputs" / "set1" / "ik.h5"
    full = view.stat().st_size
    os.truncate(view, size)
    res = run(runner, "simulate", SET1)
    assert res.exit_code == 0, res.stderr
    why = f"truncated: {size} of {full} bytes" if size else "empty file"
    assert f"outputs/set1/ik.h5 was damaged ({why}); recomputed" in res.stderr
    case = load_case(SET1)
    assert read_artifact(view, "ik").identity == pipeline.identity("ik", case)
    assert _one_case(view.parent, case)


def test_a_damaged_stored_file_is_recomputed_for_an_intact_view(workdir, runner):
    """A stored file replaced by garbage (not through the view): recomputed with a note, the
    view shows the stored file again."""
    assert run(runner, "path", SET1).exit_code == 0
    case = load_case(SET1)
    stored = workdir / "outputs" / ".store" / "path" / f"{pipeline.identity('path', case)}.h5"
    stored.unlink()
    stored.write_bytes(b"\x89HDF\r\n\x1a\n" + b"x" * 64)
    res = run(runner, "path", SET1)
    assert res.exit_code == 0, res.stderr
    assert f"{stored.relative_to(workdir)} was damaged (unreadable HDF5" in res.stderr
    view = workdir / "outputs" / "set1" / "path.h5"
    assert os.path.samefile(view, stored) and read_artifact(stored, "path").identity == pipeline.identity("path", case)


@pytest.mark.parametrize("content", ["csv", "hdf5"])
def test_a_users_file_under_a_views_name_is_never_replaced(fast, runner, content):
    """A CSV named ik.h5, or a readable HDF5 file of other content: refused (with what to do),
    unchanged, and the folder is left as it was."""
    assert run(runner, "path", SET1).exit_code == 0
    mine = fast / "outputs" / "set1" / "ik.h5"
    if content == "csv":
        mine.write_text("t,q\n0,1\n")
    else:
        with h5py.File(mine, "w") as f:
            f["mine"] = [1.0, 2.0]
    data = mine.read_bytes()
    res = run(runner, "simulate", SET1)
    failed_cleanly(res, "outputs/set1/ik.h5", "not an adeptsim artefact", "move it away or pass -o")
    assert mine.read_bytes() == data


def test_an_output_file_that_is_not_an_artefact_is_refused_with_what_to_do(workdir, runner):
    """``-o`` naming a user's CSV, or a truncated artefact: never overwritten (FILE is the
    user's choice), one line saying why and what to do."""
    Path("mine.h5").write_text("t,q\n0,1\n")
    failed_cleanly(run(runner, "path", SET1, "-o", "mine.h5"), "mine.h5: exists and is not an adeptsim artefact",
                   "move it away or choose another -o FILE")
    assert run(runner, "path", SET1, "-o", "p.h5").exit_code == 0
    os.truncate("p.h5", 100)
    failed_cleanly(run(runner, "path", SET1, "-o", "p.h5"), "p.h5: exists and cannot be read (truncated: 100 of")
    assert Path("mine.h5").read_text() == "t,q\n0,1\n" and Path("p.h5").stat().st_size == 100


# ---- a write the file system refuses --------------------------------------------------------------


def test_a_file_size_limit_during_a_stage_write_is_one_line_and_leaves_no_file(workdir, runner):
    """``ulimit -f 1000`` (1 024 000 bytes; Python ignores SIGXFSZ, so the write fails with EFBIG
    and h5py raises again when it closes the file): the ik artefact (1.6 MB) cannot be
    written: one line naming the file and the reason, exit 2, no temporary, the store holds
    only whole files (path and profile, which fit)."""
    soft, hard = resource.getrlimit(resource.RLIMIT_FSIZE)
    resource.setrlimit(resource.RLIMIT_FSIZE, (1_024_000, hard))
    try:
        res = run(runner, "ik", SET1)
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, (soft, hard))
    case = load_case(SET1)
    failed_cleanly(res, f"cannot write outputs/.store/ik/{pipeline.identity('ik', case)}.h5: File too large")
    files = sorted(p for p in (workdir / "outputs").rglob("*") if p.is_file())
    assert [p.parent.name for p in files] == ["path", "profile"]
    assert all(read_artifact(p) for p in files)


# ---- links, not copies ------------------------------------------------------------------------------


def test_a_damping_sweep_stores_path_profile_and_ik_once(workdir, runner):
    """Three damping ratios of set 2 in one root: path, profile and ik are one file each (the
    store's, hard-linked from the three case folders: 6 distinct files, not 12); each folder
    records its case once (case.yaml) and each view reads as its folder's case."""
    ratios = (0.01, 0.02, 0.03)
    for d in ratios:
        assert run(runner, "simulate", SET2, *FAST, "--set", f"simulation.damping_ratio={d}").exit_code == 0
    root = workdir / "outputs"
    files = [p for p in root.rglob("*.h5")]
    inodes = {p.stat().st_ino: p.stat().st_size for p in files}
    assert len(files) == 3 * 4 + 6 and len(inodes) == 3 + 3
    for stage in ("path", "profile", "ik"):
        (stored,) = (root / ".store" / stage).iterdir()
        assert stored.stat().st_nlink == 4
    assert sum(inodes.values()) == sum(p.stat().st_size for p in root.glob(".store/*/*.h5"))
    for d in ratios:
        case = load_case(SET2, FAST[1:] + [f"simulation.damping_ratio={d}"])
        folder = pipeline.case_folder(case, root, load_case(SET2))
        assert load_case(folder / "case.yaml").full_hash() == case.full_hash()
        assert _one_case(folder, case) is case
