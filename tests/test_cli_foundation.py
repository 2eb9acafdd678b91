"""CLI layer of the foundation: --json, --set, artefact provenance, staleness, bad input.

Every bad input must end with a one-line message naming the file and the field, exit code 2,
no traceback and no artefact left behind.
"""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import pytest

from adeptsim.cli import app
from adeptsim.artifacts import SCHEMA_VERSION

SET1 = "cases/thesis/set1.yaml"


def run(runner, *args):
    return runner.invoke(app, [str(a) for a in args])


def assert_clean_failure(res, *needles, outputs=Path("outputs")):
    assert res.exit_code == 2, (res.exit_code, res.stdout, res.stderr)
    err = res.stderr.strip()
    assert len(err.splitlines()) == 1, err
    assert "Traceback" not in err
    for n in needles:
        assert n in err, (n, err)
    leftovers = [p for p in outputs.rglob("*") if p.is_file()] if outputs.exists() else []
    assert leftovers == [], leftovers


def write_case(tmp: Path, text: str, name="bad.yaml") -> Path:
    p = tmp / name
    p.write_text(text)
    return p


def test_path_json_and_artifact(workdir, runner):
    res = run(runner, "path", SET1, "--json")
    assert res.exit_code == 0, res.stderr
    out = json.loads(res.stdout)
    assert set(out) >= {"total_length_m", "blend_length_m"}
    # two corners of 42.156 mm (Table 3.1, Lame) replace 2 x (25 + 25) mm of legs: L_total = 0.4 - 2*0.05 + 2*0.042156
    assert out["total_length_m"] == pytest.approx(0.4 - 0.1 + 2 * 0.042156, abs=2e-5)
    f = workdir / "outputs/set1/path.h5"
    with h5py.File(f) as h:
        assert h.attrs["stage"] == "path"
        assert int(h.attrs["schema_version"]) == SCHEMA_VERSION
        for key in ("adeptsim_version", "case_yaml", "case_hash", "identity", "upstream_hashes"):
            assert key in h.attrs
        per_dataset = {}

        def check_units(name, obj):
            if isinstance(obj, h5py.Dataset):
                assert "units" in obj.attrs, name
                per_dataset[name] = str(obj.attrs["units"])
        h.visititems(check_units)
        assert json.loads(h.attrs["units_json"]) == per_dataset   # the root copy a reader uses
    from adeptsim.artifacts import read_artifact

    assert read_artifact(f).units == per_dataset


def test_profile_runs_missing_upstream_and_reuses_fresh(workdir, runner):
    res = run(runner, "profile", SET1, "--json")
    assert res.exit_code == 0, res.stderr
    out = json.loads(res.stdout)
    assert out["max_speed_m_s"] > 0 and out["max_accel_m_s2"] > 0
    assert (workdir / "outputs/set1/path.h5").is_file()
    assert "running upstream stage 'path'" in res.stderr
    mtime = (workdir / "outputs/set1/path.h5").stat().st_mtime_ns
    # changing the cycle time must not redo the path (the path does not depend on it)
    res2 = run(runner, "profile", SET1, "--set", "profile.cycle_time=0.5", "--json")
    assert res2.exit_code == 0, res2.stderr
    assert "running upstream stage 'path'" not in res2.stderr  # path does not read the key: reused
    res3 = run(runner, "profile", SET1, "--json")
    assert "running upstream" not in res3.stderr
    assert (workdir / "outputs/set1/path.h5").stat().st_mtime_ns == mtime
    assert json.loads(res3.stdout) == out  # same case, same numbers


def test_set_overrides_get_their_own_folder(workdir, runner):
    run(runner, "path", SET1)
    res = run(runner, "path", SET1, "--set", "path.blend.type=polar", "--json")
    assert res.exit_code == 0, res.stderr
    dirs = sorted(p.name for p in (workdir / "outputs").iterdir() if not p.name.startswith("."))  # .store
    assert dirs[0] == "set1" and len(dirs) == 2 and dirs[1].startswith("set1-")
    assert json.loads(res.stdout)["blend_length_m"] == pytest.approx(0.041106, abs=1e-5)  # Table 3.1, polar


def test_stale_upstream_is_rerun(workdir, runner):
    # the case folder shows artefacts of the store; a view that holds other inputs (here a
    # polar path copied over the Lame one) is kept in the store and replaced by the right one
    import shutil

    out = workdir / "outputs/set1"
    run(runner, "profile", SET1)
    run(runner, "path", SET1, "--set", "path.blend.type=polar", "-o", "polar.h5")
    shutil.copyfile("polar.h5", "tmp.h5")
    Path("tmp.h5").replace(out / "path.h5")  # a new file, not a write into the stored one
    res = run(runner, "profile", SET1)
    assert res.exit_code == 0
    assert "held other inputs" in res.stderr
    with h5py.File(out / "path.h5") as f, h5py.File(out / "profile.h5") as g:
        assert json.loads(g.attrs["upstream_hashes"])["path"] == f.attrs["identity"]
    with h5py.File("polar.h5") as f:
        assert (workdir / "outputs/.store/path" / f"{f.attrs['identity']}.h5").is_file()


def test_explicit_upstream_checked(workdir, runner):
    run(runner, "path", SET1, "--set", "path.blend.type=polar", "-o", "other_path.h5")
    res = run(runner, "profile", SET1, "--path", "other_path.h5")
    assert_clean_failure(res, "other_path.h5", "different case")
    ok = run(runner, "path", SET1, "-o", "mine.h5")
    assert ok.exit_code == 0
    res = run(runner, "profile", SET1, "--path", "mine.h5", "--json")
    assert res.exit_code == 0, res.stderr
    assert "running upstream" not in res.stderr


def test_wrong_stage_and_corrupt_artifacts(workdir, runner):
    run(runner, "profile", SET1, "-o", "prof.h5")
    res = run(runner, "profile", SET1, "--path", "prof.h5", "-o", "x.h5")
    assert res.exit_code == 2 and "stage 'profile'" in res.stderr and "expected a 'path'" in res.stderr
    assert not Path("x.h5").exists()
    Path("junk.h5").write_bytes(b"not an hdf5 file at all")
    res = run(runner, "profile", SET1, "--path", "junk.h5", "-o", "y.h5")
    assert res.exit_code == 2 and "junk.h5" in res.stderr and "not an HDF5" in res.stderr
    assert not Path("y.h5").exists()
    with h5py.File("foreign.h5", "w") as f:
        f["x"] = 1.0
    res = run(runner, "profile", SET1, "--path", "foreign.h5", "-o", "z.h5")
    assert res.exit_code == 2 and "not an adeptsim artefact" in res.stderr


def test_refuses_to_overwrite_foreign_file(workdir, runner):
    Path("notes.txt").write_text("precious")
    res = run(runner, "path", SET1, "-o", "notes.txt")
    assert res.exit_code == 2 and "refusing to overwrite" in res.stderr
    assert Path("notes.txt").read_text() == "precious"


BAD_CASES = [
    # (yaml text, --set overrides, expected substrings in the one-line error)
    ("name: x\nrobot: {colour: red}\n", [], ["robot.colour", "unknown key"]),
    ("name: x\npayload: heavy\n", [], ["payload", "valid number"]),
    ("name: x\nrobot: {proximal: {length: -0.2, diameter: 0.035}}\n", [], ["robot.proximal.length", "greater than or equal to 0.001"]),
    ("name: x\npath: {traverse: 0}\n", [], ["path.traverse", "greater than 0"]),
    ("name: x\npath: {blend: {type: polar, d: 0.025, e: 0.02}}\n", [], ["path", "polar", "must be equal"]),
    ("name: x\npath: {blend: {type: lame, d: 0.03}}\n", [], ["path", "exceeds lift"]),
    ("name: x\npath: {blend: {type: lame, e: 0.2}}\n", [], ["path", "traverse"]),
    ("name: x\npath: {blend: {type: spline}}\n", [], ["path.blend.type", "lame"]),
    ("name: x\nprofile: {law: trapezoid, accel_fraction: 0.7}\n", [], ["profile.accel_fraction", "0.5"]),
    ("name: x\nprofile: {law: poly7, accel_fraction: 0.25}\n", [], ["profile", "only to law 'trapezoid'"]),
    ("name: x\n", ["path.blend.d=-1"], ["path.blend.d", "--set"]),
    ("name: x\n", ["nonsense"], ["--set", "dotted.key=value"]),
    ("name: x\n", ["name.first=3"], ["name", "not a section"]),
    ("name: x\npath:\n  blend: {type: lame\n", [], ["malformed YAML", "line"]),
    ("- just\n- a list\n", [], ["mapping"]),
]


@pytest.mark.parametrize("text,sets,needles", BAD_CASES)
@pytest.mark.parametrize("stage", ["path", "profile"])
def test_bad_case_files(workdir, runner, stage, text, sets, needles):
    case = write_case(workdir, text)
    args = [stage, case]
    for s in sets:
        args += ["--set", s]
    res = run(runner, *args)
    assert_clean_failure(res, "bad.yaml", *needles)


def test_clothoid_past_ratio_limit(workdir, runner):
    case = write_case(workdir, "name: x\npath: {blend: {type: clothoid, d: 0.025, e: 0.05}}\n")
    res = run(runner, "path", case)
    assert_clean_failure(res, "bad.yaml", "path.blend.e", "largest admissible e")


def test_missing_case_file(workdir, runner):
    res = run(runner, "path", "nope.yaml")
    assert_clean_failure(res, "nope.yaml", "not found")


def test_schema_lists_the_interface_keys(runner):
    res = runner.invoke(app, ["schema"])
    assert res.exit_code == 0
    schema = json.loads(res.stdout)
    text = json.dumps(schema)
    for key in ("base_offset", "working_mode", "youngs_modulus", "payload", "gravity", "pick", "lift",
                "traverse", "degree", "cycle_time", "accel_fraction", "rate"):
        assert key in text, key


def test_the_first_example_case_validates(tmp_path):
    """The first example case of the project, verbatim, is a valid case; its old key names
    (``modes``) are accepted with one renamed-key warning each."""
    from adeptsim.errors import RenamedKeyWarning
    from adeptsim.spec import load_case

    text = """
name: set1-lame-poly7
robot:
  base_offset: 0.1                 # a
  proximal: {length: 0.24, diameter: 0.035, modes: 3}
  distal: {length: 0.38079, diameter: 0.035, modes: 3}
  density: 2710.0
  youngs_modulus: 70.0e9
  working_mode: [1, -1]            # eps for the left and right leg, eq. 2.61/2.63
gravity: [0.0, 9.81]
payload: 0.1                       # kg at the end effector
path:
  pick: [-0.175, 0.325]            # start point
  lift: 0.025                      # h, towards the base (-y)
  traverse: 0.35                   # L, along +x
  blend: {type: lame, d: 0.025, e: 0.025, degree: 3}   # lame | clothoid | polar | sharp
profile: {law: poly7, cycle_time: 0.3}                 # poly7 | trapezoid | bangbang
sampling: {rate: 20000.0}
"""
    p = tmp_path / "c.yaml"
    p.write_text(text)
    with pytest.warns(RenamedKeyWarning) as seen:
        case = load_case(p)
    assert sorted(str(w.message).split()[3] for w in seen) == ["robot.distal.modes", "robot.proximal.modes"]
    assert case.robot.working_mode == (1, -1) and case.robot.proximal.n_modes == 3
    assert case.profile.cycle_time == 0.3


def test_overrides_do_not_touch_the_file(workdir):
    from adeptsim.spec import load_case

    before = Path(SET1).read_text()
    case = load_case(SET1, ["profile.cycle_time=0.5", "path.blend.type=polar"])
    assert case.profile.cycle_time == 0.5 and case.path.blend.type == "polar"
    assert Path(SET1).read_text() == before
