"""Artefact identity (issue 13): an artefact is named by the inputs it reads, so runs with other
options never share a file, equal inputs share one, upstream work is done once per identity
and ``-o`` never replaces an artefact of other inputs."""

from __future__ import annotations

import json
import os
from collections import Counter
from pathlib import Path

import h5py
import pytest

from adeptsim import pipeline
from adeptsim.spec import load_case
from cli_helpers import failed_cleanly, run

SET1 = "cases/thesis/set1.yaml"
#: A cheaper set 1 (coarser trajectory samples, a short hold): same code paths, less work.
FAST = ["--set", "sampling.rate=2000", "--set", "simulation.hold_time=0.02"]


def _attrs(path) -> dict:
    with h5py.File(path, "r") as f:
        return {k: f.attrs[k] for k in ("stage", "identity", "case_hash")} | {"json": json.loads(f.attrs["json"])}


def test_identity_covers_each_result_changing_option():
    case = load_case(SET1)
    sim = {pipeline.identity("simulate", case, o) for o in
           ({}, {"nonlinear": True}, {"direct": True}, {"direct": True, "nonlinear": True})}
    assert len(sim) == 4
    names = {pipeline.view_name("simulate", case, o) for o in ({}, {"nonlinear": True}, {"direct": True})}
    assert names == {"simulate.h5", "simulate-nonlinear.h5", "simulate-direct.h5"}
    modal = [{}, {"points": [[0.35, 0.3]]}, {"grid": 20}, {"grid": 21}, {"payload": 1.0},
             {"load": [100.0, 0.0]}, {"along": True}]
    assert len({pipeline.identity("modal", case, o) for o in modal}) == len(modal)
    assert len({pipeline.view_name("modal", case, o) for o in modal}) == len(modal)
    # the defaults spelled out are the defaults: same identity, same file
    assert pipeline.identity("modal", case, {"points": [case.path.pick], "payload": case.payload}) == \
        pipeline.identity("modal", case, {})
    assert pipeline.identity("workspace", case, {"grid": 201}) == pipeline.identity("workspace", case, {})
    # a key a stage does not read leaves its identity alone; one it reads changes it
    damped = load_case(SET1, ["simulation.damping_ratio=0.05"])
    for st in ("path", "profile", "ik"):
        assert pipeline.identity(st, damped) == pipeline.identity(st, case), st
    assert pipeline.identity("simulate", damped) != pipeline.identity("simulate", case)
    heavier = load_case(SET1, ["payload=6"])
    for st in ("path", "profile", "ik"):  # the thesis's laws do not read the payload
        assert pipeline.identity(st, heavier) == pipeline.identity(st, case), st
    shaped = load_case(SET1, ["profile.shaper={type: zv}"])  # frequency auto: the modal model reads it
    assert pipeline.identity("profile", load_case(SET1, ["profile.shaper={type: zv}", "payload=6"])) != \
        pipeline.identity("profile", shaped)
    slower = load_case(SET1, ["profile.cycle_time=0.5"])
    assert pipeline.identity("path", slower) == pipeline.identity("path", case)
    assert pipeline.identity("profile", slower) != pipeline.identity("profile", case)
    assert pipeline.identity("ik", slower) != pipeline.identity("ik", case)  # through its upstream


def test_modal_options_keep_their_own_artefacts(workdir, runner):
    outs = {}
    for opts in ([], ["--point", "0.35,0.3"], ["--payload", "1"], ["--load", "100,0"], ["--grid", "12"]):
        res = run(runner, "modal", SET1, *opts, "--json")
        assert res.exit_code == 0, res.stderr
        outs[" ".join(opts)] = json.loads(res.stdout)
    files = sorted(Path("outputs/set1").glob("modal*.h5"))
    assert len(files) == 5, files
    ids = {_attrs(f)["identity"] for f in files}
    assert len(ids) == 5
    # every option is in the JSON: tool mass, points, load, mode
    assert outs["--payload 1"]["payload_kg"] == 1.0 and outs[""]["payload_kg"] == 0.1
    assert outs["--point 0.35,0.3"]["points"] == [[0.35, 0.3]]
    assert outs["--load 100,0"]["load_n"] == [100.0, 0.0] and outs["--grid 12"]["mode"] == "grid"
    # the heavier tool lowers the first frequency (a heavier end mass, the same stiffness)
    assert outs["--payload 1"]["frequencies_hz"][0][0] < outs[""]["frequencies_hz"][0][0]


@pytest.mark.slow
def test_simulate_formulations_keep_their_own_artefacts(workdir, runner, counts):
    lin = run(runner, "simulate", SET1, *FAST, "--json")
    assert lin.exit_code == 0, lin.stderr
    nl = run(runner, "simulate", SET1, *FAST, "--nonlinear", "--json")
    assert nl.exit_code == 0, nl.stderr
    assert json.loads(lin.stdout)["formulation"] == "linearised" and json.loads(lin.stdout)["direct"] is False
    assert json.loads(nl.stdout)["formulation"] == "nonlinear"
    folder = next(Path("outputs").glob("set1-*"))
    a, b = _attrs(folder / "simulate.h5"), _attrs(folder / "simulate-nonlinear.h5")
    assert a["identity"] != b["identity"] and a["json"]["formulation"] == "linearised"
    assert counts["simulate"] == 2 and counts["ik"] == 1 and counts["profile"] == 1 and counts["path"] == 1


def test_override_equal_to_the_base_value_reuses_the_base_artefact(workdir, runner, counts):
    base = run(runner, "ik", SET1, "--json")
    assert base.exit_code == 0, base.stderr
    same = run(runner, "ik", SET1, "--set", "profile.cycle_time=0.3", "--json")  # set1's own value
    assert same.exit_code == 0, same.stderr
    assert "up to date: outputs/set1/ik.h5" in same.stderr
    assert json.loads(same.stdout) == json.loads(base.stdout)
    assert sorted(p.name for p in Path("outputs").iterdir() if not p.name.startswith(".")) == ["set1"]
    assert counts == Counter({"path": 1, "profile": 1, "ik": 1})
    # one artefact: the view in the case folder is the stored file itself
    ident = _attrs("outputs/set1/ik.h5")["identity"]
    assert os.path.samefile("outputs/set1/ik.h5", f"outputs/.store/ik/{ident}.h5")


@pytest.mark.slow
def test_damping_sweep_runs_path_profile_and_ik_once(workdir, runner, counts):
    seen = []
    for zeta in (0.0, 0.02, 0.05):
        res = run(runner, "simulate", SET1, *FAST, "--set", f"simulation.damping_ratio={zeta}", "--json")
        assert res.exit_code == 0, res.stderr
        seen.append(json.loads(res.stdout))
    assert counts == Counter({"path": 1, "profile": 1, "ik": 1, "simulate": 3})
    # three case folders, each showing its upstream and its own simulate artefact
    folders = sorted(p for p in Path("outputs").iterdir() if not p.name.startswith("."))
    assert len(folders) == 3
    ik_ids = {_attrs(f / "ik.h5")["identity"] for f in folders}
    assert len(ik_ids) == 1
    # damping takes energy out of the residual vibration: it can only shrink
    res_vib = [m["residual_vibration_m"] for m in seen]
    assert res_vib[2] < res_vib[1] < res_vib[0]


def test_output_cannot_clobber_an_upstream_artefact(workdir, runner, counts):
    ok = run(runner, "ik", SET1)
    assert ok.exit_code == 0, ok.stderr
    before = _attrs("outputs/set1/ik.h5")
    res = run(runner, "simulate", SET1, "-o", "outputs/set1/ik.h5")
    assert failed_cleanly(res, "outputs/set1/ik.h5", "other inputs")
    assert _attrs("outputs/set1/ik.h5") == before and counts["simulate"] == 0
    res = run(runner, "path", SET1, "--set", "path.blend.type=polar", "-o", "outputs/set1/path.h5")
    assert failed_cleanly(res, "other inputs")
    store = next(Path("outputs/.store/ik").glob("*.h5"))
    res = run(runner, "ik", SET1, "-o", store)
    assert failed_cleanly(res, "store")
    # -o with the same inputs is fine, and writes only there
    res = run(runner, "path", SET1, "-o", "mine/path.h5", "--json")
    assert res.exit_code == 0 and Path("mine/path.h5").is_file()


def test_views_of_another_case_with_the_same_inputs_are_links_read_as_this_case(workdir, runner):
    """A view is a hard link to the stored file (made for set1); read in the folder of
    ``other``, whose ``case.yaml`` names the case, it is other's (report/collect classify by it)."""
    import os

    from adeptsim.artifacts import read_artifact

    Path("other.yaml").write_text(Path(SET1).read_text().replace("name: set1", "name: other"))
    assert run(runner, "path", SET1).exit_code == 0
    res = run(runner, "path", "other.yaml", "--json")
    assert res.exit_code == 0 and "up to date" in res.stderr  # same inputs: not recomputed
    assert os.path.samefile("outputs/set1/path.h5", "outputs/other/path.h5")
    a, b = read_artifact("outputs/set1/path.h5"), read_artifact("outputs/other/path.h5")
    assert a.identity == b.identity and a.case_hash != b.case_hash
    assert "name: other" in b.case_yaml and "name: set1" in a.case_yaml


def test_collect_names_the_keys_and_options_that_differ_in_a_stable_order(workdir, runner):
    for d in (0.04, 0.03, 0.035):  # 0.035 is set 1's own value: the base folder
        assert run(runner, "modal", SET1, "--set", f"robot.proximal.diameter={d}").exit_code == 0
    assert run(runner, "modal", SET1, "--payload", "1").exit_code == 0
    res = run(runner, "collect", "outputs", "--stage", "modal", "--csv", "modal.csv")
    assert res.exit_code == 0, res.stderr
    import csv

    rows = list(csv.DictReader(open("modal.csv")))
    cols = list(rows[0])
    assert cols[:4] == ["artefact", "stage", "name", "robot.proximal.diameter"]
    assert "option.payload" in cols and "option.mode" in cols and "payload" not in cols
    # by name, then by the differing key, then by the options
    got = [(r["robot.proximal.diameter"], r["option.payload"]) for r in rows]
    assert got == [("0.03", "0.1"), ("0.035", "0.1"), ("0.035", "1.0"), ("0.04", "0.1")]
    # a stiffer proximal link raises the first frequency; a heavier tool lowers it
    f1 = [float(r["frequencies_hz_0_0"]) for r in rows]
    assert f1[0] < f1[1] < f1[3] and f1[2] < f1[1]
    again = run(runner, "collect", "outputs", "--stage", "modal")
    assert again.stdout == Path("modal.csv").read_text()  # same artefacts, same table
