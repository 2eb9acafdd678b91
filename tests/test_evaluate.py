"""The in-process API (issue 9 item 3): ``adeptsim.evaluate`` returns what ``--json`` prints,
shares upstream work across a batch, raises typed errors and stays light to import."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from collections import Counter
from pathlib import Path

import h5py
import pytest

from adeptsim.errors import AdeptError, InputError
from adeptsim.study import evaluate as ev
from cli_helpers import run

SET1 = "cases/thesis/set1.yaml"
FAST = ["sampling.rate=2000", "simulation.hold_time=0.02"]
API_PAGE = Path(__file__).resolve().parents[1] / "docs" / "api.md"


def _sets(overrides):
    return [a for o in overrides for a in ("--set", o)]


def test_import_adeptsim_stays_light():
    code = ("import sys, adeptsim; f = adeptsim.evaluate; "
            "heavy = [m for m in ('scipy.signal', 'matplotlib', 'optuna', 'dask', 'toppra', 'ruckig', 'exudyn', "
            "'h5py', 'adeptsim.dynamics') if m in sys.modules]; print(heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout


@pytest.mark.slow
def test_evaluate_equals_the_cli_json(workdir, runner, counts):
    for stage, args, options in (("ik", [], None),
                                 ("modal", ["--point", "0.35,0.3", "--payload", "1"],
                                  {"points": [[0.35, 0.3]], "payload": 1.0})):
        res = run(runner, stage, SET1, *args, "--json")
        assert res.exit_code == 0, res.stderr
        assert ev.evaluate(SET1, stage=stage, options=options) == json.loads(res.stdout), stage
    # with write=True: the same dict plus the path of the artefact, which the CLI made already
    w = ev.evaluate(SET1, stage="ik", write=True)
    assert w.pop("artifact") == str(Path("outputs/set1/ik.h5"))
    assert w == json.loads(run(runner, "ik", SET1, "--json").stdout)
    assert counts["ik"] == 2  # once by the CLI (disk), once in memory (write=False); write=True reused it


@pytest.mark.slow
def test_simulate_equals_the_cli_json_from_a_case_path_data_or_object(workdir, runner, counts):
    res = run(runner, "simulate", SET1, *_sets(FAST), "--json")
    assert res.exit_code == 0, res.stderr
    cli = json.loads(res.stdout)
    import yaml

    from adeptsim.spec import load_case

    data = yaml.safe_load(Path(SET1).read_text())
    assert ev.evaluate(SET1, overrides=FAST) == cli
    assert ev.evaluate(data, overrides=FAST) == cli
    assert ev.evaluate(load_case(SET1, FAST)) == cli
    # the CLI once (on disk); the three in-process forms are one identity, computed once in memory
    assert counts["simulate"] == 2 and counts["ik"] == 2


@pytest.mark.slow
def test_batch_over_damping_runs_path_profile_and_ik_once(workdir, counts):
    zetas = (0.0, 0.01, 0.05)
    out = ev.evaluate_many([(SET1, FAST + [f"simulation.damping_ratio={z}"]) for z in zetas])
    assert counts == Counter({"path": 1, "profile": 1, "ik": 1, "simulate": 3})
    # damping removes energy from the residual vibration, and the undamped run never settles
    vib = [m["residual_vibration_m"] for m in out]
    assert vib[0] > vib[1] > vib[2]
    assert out[0]["settling_time_s"] is None and out[2]["settling_time_s"] is not None
    assert not Path("outputs").exists()  # write=False touches no disk


def test_batch_over_payloads_shares_path_profile_and_ik(workdir, counts):
    out = ev.evaluate_many([(SET1, [f"payload={m}"]) for m in (0.1, 1.0, 6.0)], stage="ik")
    assert counts == Counter({"path": 1, "profile": 1, "ik": 1}) and out[0] == out[1] == out[2]


def test_batch_errors_are_returned_or_raised(workdir, counts):
    cases = [(SET1, ["payload=-1"]), SET1]
    got = ev.evaluate_many(cases, stage="profile", errors="return")
    assert isinstance(got[0], InputError) and got[0].field == "payload"
    assert got[1]["cycle_time_s"] == 0.3
    with pytest.raises(InputError):
        ev.evaluate_many(cases, stage="profile")


@pytest.mark.parametrize("kwargs,field", [
    (dict(overrides=["payload=-1"]), "payload"),
    (dict(overrides=["robot.colour=red"]), "robot.colour"),
    (dict(overrides=["nonsense"]), "--set"),
    (dict(stage="nope"), "stage"),
    (dict(options={"foo": 1}), "options"),
    (dict(options={"torques": "tau.csv"}), "--torques"),
    (dict(stage="ik", options={"grid": 31}), "options"),
])
def test_bad_input_raises_typed_errors_and_prints_nothing(workdir, capsys, kwargs, field):
    with pytest.raises(InputError) as info:
        ev.evaluate(SET1, **kwargs)
    assert info.value.field == field
    assert capsys.readouterr() == ("", "")
    assert not Path("outputs").exists()


def test_bad_case_data_and_missing_files(workdir):
    with pytest.raises(InputError) as info:
        ev.evaluate({"name": "x", "payload": "heavy"}, stage="path")
    assert info.value.field == "payload" and "case data" in str(info.value)
    with pytest.raises(AdeptError):
        ev.evaluate("no/such/case.yaml", stage="path")
    with pytest.raises(InputError):
        ev.evaluate(42, stage="path")
    # a partial section takes the defaults of the rest
    assert ev.evaluate({"name": "x", "path": {"lift": 0.025}}, stage="path")["total_length_m"] > 0


def _api_page_example() -> str:
    text = API_PAGE.read_text()
    section = text.split("## Evaluating cases in a program", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, re.S)
    assert blocks, "docs/api.md: no python example in the section 'Evaluating cases in a program'"
    return blocks[0]


@pytest.mark.slow
def test_api_page_example_runs(workdir):
    code = _api_page_example()
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=workdir, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip(), "the example prints its results"


def test_an_output_root_that_cannot_be_written_is_a_typed_error(workdir):
    Path("blocked").write_text("a file, not a folder")
    with pytest.raises(AdeptError) as info:
        ev.evaluate(SET1, stage="path", write=True, out_root="blocked/outputs")
    assert "blocked" in str(info.value)


@pytest.mark.parametrize("options,field", [
    ({"load": [float("inf"), 0.0]}, "--load"),
    ({"payload": float("inf")}, "--payload"),
    ({"payload": -1.0}, "--payload"),
    ({"grid": 5000}, "--grid"),
    ({"points": [[float("nan"), 0.3]]}, "--point"),
    ({"points": "abc"}, "--point"),
    ({"along": True, "grid": 20}, "--point/--grid/--along"),
    ({"grid": 20, "load": [1.0, 0.0]}, "--load"),
])
def test_modal_options_are_checked_before_anything_runs(workdir, counts, options, field):
    with pytest.raises(InputError) as info:
        ev.evaluate(SET1, stage="modal", options=options)
    assert info.value.field == field and sum(counts.values()) == 0


def test_the_memory_cache_does_not_outlive_the_files(workdir, counts):
    import shutil

    first = ev.evaluate(SET1, stage="profile", write=True)
    shutil.rmtree("outputs")  # the cache still holds path and profile; their files are gone
    again = ev.evaluate(SET1, stage="profile", write=True)
    assert Path(again["artifact"]).is_file() and Path("outputs/set1/path.h5").is_file()
    assert again == first
    # both came from memory and were written again, not computed again
    assert counts["path"] == 1 and counts["profile"] == 1
    with h5py.File("outputs/set1/profile.h5") as f:
        ident = json.loads(f.attrs["upstream_hashes"])["path"]
    assert Path(f"outputs/.store/path/{ident}.h5").is_file()
