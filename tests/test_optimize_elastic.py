"""``optimize`` with the ``elastic_optimal`` law: the start trial (elastic_optimal on the base
case's path, enqueued once by the process that creates the study), the keys that do not
apply to the law, and the refusal of a space whose law needs motors the case lacks.

The study-mechanics tests replace the evaluation of a design by a closed-form stand-in, so
that no optimal control problem is solved; the last test runs a real three-trial study."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import optuna
import pytest
import yaml

from adeptsim.spec import Case, load_case
from adeptsim.study import optimize as opt
from adeptsim.study import optimize_problem as problem
from optimize_helpers import draw
from adeptsim.study.optimize_results import best_case_yaml, design_data
from adeptsim.study.optimize_run import create, run
from adeptsim.study.optimize_space import apply_params
from cli_helpers import failed_cleanly
from cli_helpers import run as cli

REPO = Path(__file__).resolve().parents[1]
ELASTIC = REPO / "cases" / "optimize" / "adept_6kg_elastic.yaml"
PLAIN = REPO / "cases" / "optimize" / "adept_6kg.yaml"
#: The start trial of adept_6kg_elastic.yaml: its base path (Lame, d = e = 25 mm, degree 3).
START = {"path.blend.type": "lame", "profile.law": "elastic_optimal", "path.blend.d": 0.025,
         "path.blend.e": 0.025, "path.blend.degree": 3.0}


def _fake(data: dict) -> dict:
    """Stand-in for the simulation: elastic_optimal is fast on the base path, other designs slower."""
    b, law = data["path"]["blend"], data["profile"]["law"]
    t_f = 0.24 if law == "elastic_optimal" else data["profile"]["cycle_time"]
    t_f += 0.1 * abs(b["e"] - 0.025) + 0.01 * (b["type"] != "lame")
    return {"total_time": t_f, "cycle_time": t_f, "settling_time": 0.0, "settled": 1.0, "max_torque": 60.0,
            "max_torque_left": 60.0, "max_torque_right": 59.0, "residual_vibration": 1e-6,
            "rms_accel_error": 1.0, "max_deflection": 1e-5, "max_joint_rate": 8.0, "min_transmission": 0.6}


@pytest.fixture
def fake(monkeypatch):
    calls = []

    def f(data):
        calls.append(data)
        return _fake(data)

    monkeypatch.setattr(problem, "design_metrics", f)
    return calls


def _case(path=ELASTIC, space=None, **over) -> Case:
    data = yaml.safe_load(open(path))
    if space is not None:
        data["optimize"]["space"] = space
    data["optimize"].update(over)
    return Case.model_validate(data)


def _starts(db: Path, name="adept_6kg_elastic"):
    st = optuna.load_study(study_name=name, storage=f"sqlite:///{db}")
    return st, [t for t in st.trials if opt.START_ATTR in t.user_attrs]


def test_start_params_are_what_the_sampler_suggests():
    params, notes = problem.start_params(_case())
    assert params == START and notes == []
    # a clothoid base: its e under the sampler's name; a base value outside its range is clipped
    data = yaml.safe_load(open(ELASTIC))
    data["path"]["blend"] = {"type": "clothoid", "d": 0.025, "e": 0.04}
    data["optimize"]["space"]["path.blend.d"] = {"low": 0.005, "high": 0.02}
    params, notes = problem.start_params(Case.model_validate(data))
    assert params == {"path.blend.type": "clothoid", "profile.law": "elastic_optimal", "path.blend.d": 0.02,
                      "path.blend.e|clothoid": pytest.approx(0.02 * 1.7795, rel=1e-3)}
    assert "path.blend.d = 0.025" in notes[0] and "clipped to 0.02" in notes[0]
    assert "path.blend.e|clothoid = 0.04" in notes[1]  # the window moved with the clipped d
    # no start trial without elastic_optimal among the laws, or with a base design outside the space
    assert problem.start_params(_case(PLAIN))[0] is None
    data["optimize"]["space"]["path.blend.type"] = ["lame", "polar"]
    params, notes = problem.start_params(Case.model_validate(data))
    assert params is None and "not among the choices" in notes[0]


def test_the_start_trial_is_enqueued_once_and_is_trial_0(fake, tmp_path):
    case = _case(trials=3)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        s = run(case, tmp_path / "o", figures=False)
    assert not [w for w in caught if "Fixed parameter" in str(w.message)]  # none outside its distribution
    st, starts = _starts(tmp_path / "o" / "study.db")
    assert len(starts) == 1 and starts[0].number == 0 and starts[0].state.name == "COMPLETE"
    assert starts[0].params == START and starts[0].user_attrs["params"]["profile.law"] == "elastic_optimal"
    first = fake[0]
    assert first["profile"]["law"] == "elastic_optimal" and first["path"]["blend"]["e"] == 0.025
    assert s["start"]["trial"] == 0 and s["start"]["feasible"]
    assert s["best"]["objectives"]["total_time"] <= s["start"]["objectives"]["total_time"]
    assert len(st.trials) == 3 and s["n_trials"] == 3
    # resume, extended: no second start trial
    again = run(load_case(ELASTIC, ["optimize.trials=5"]), tmp_path / "o", figures=False)
    st, starts = _starts(tmp_path / "o" / "study.db")
    assert len(starts) == 1 and len(st.trials) == 5 and again["start"]["trial"] == 0


def test_only_the_creator_enqueues(fake, tmp_path):
    case = _case(trials=2)
    storage = opt.open_storage(f"sqlite:///{tmp_path / 's.db'}")
    a, created_a = opt.open_study(case, storage, "x")
    b, created_b = opt.open_study(case, storage, "x", worker=1)  # another --jobs process, a cluster client
    assert (created_a, created_b) == (True, False)
    create(case, storage, "x")  # the command's own open of an existing study
    waiting = [t for t in b.get_trials() if t.state.name == "WAITING"]
    assert len(waiting) == 1 and waiting[0].user_attrs[opt.START_ATTR]
    opt.run_trials(case, storage, "x", worker=1)  # whoever runs first takes it
    _, starts = _starts(tmp_path / "s.db", "x")
    assert [t.number for t in starts] == [0]


def test_an_interrupted_start_trial_is_enqueued_again(fake, tmp_path):
    case = _case(trials=3)

    def interrupting(data):
        raise KeyboardInterrupt

    mp = pytest.MonkeyPatch()
    mp.setattr(problem, "design_metrics", interrupting)
    with pytest.raises(KeyboardInterrupt):
        run(case, tmp_path / "o", figures=False)
    mp.undo()
    _, starts = _starts(tmp_path / "o" / "study.db")
    assert [t.state.name for t in starts] == ["FAIL"]
    s = run(case, tmp_path / "o", figures=False)
    st, starts = _starts(tmp_path / "o" / "study.db")
    assert [(t.number, t.state.name) for t in starts] == [(0, "FAIL"), (1, "COMPLETE")]
    assert starts[1].params == START and s["start"]["trial"] == 1 and s["n_trials"] == 3
    run(case, tmp_path / "o", figures=False)  # finished: nothing more
    assert len(_starts(tmp_path / "o" / "study.db")[1]) == 2


def test_cluster_client_runs_the_start_trial_once(fake, tmp_path):
    from distributed import Client

    from adeptsim.study.optimize_cluster import run_trials_on_cluster

    case = _case(trials=3)
    storage = opt.open_storage(f"sqlite:///{tmp_path / 'c.db'}")
    create(case, storage, "c")
    with Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None) as client:
        run_trials_on_cluster(case, storage, "c", client)
    st, starts = _starts(tmp_path / "c.db", "c")
    assert len(starts) == 1 and starts[0].params == START and starts[0].state.name == "COMPLETE"
    assert sum(t.state.name == "COMPLETE" for t in st.trials) == 3


def _draw(case, n, seed=2):
    """The designs of n seeded random draws that the sampler does not prune."""
    return [d for d in draw(case, n, seed) if d is not None]


def test_cycle_time_is_no_dimension_of_a_law_that_finds_its_own():
    space = {"profile.law": ["poly7", "trapezoid", "elastic_optimal", "time_optimal"],
             "profile.cycle_time": {"low": 0.25, "high": 0.45}, "profile.accel_fraction": {"low": 0.1, "high": 0.5}}
    draws = _draw(_case(space=space), 40)
    laws = {data["profile"]["law"] for data, _, _ in draws}
    assert laws == set(space["profile.law"])
    for data, params, suggested in draws:
        law = data["profile"]["law"]
        own = law in ("elastic_optimal", "time_optimal")
        assert ("profile.cycle_time" in params) == ("profile.cycle_time" in suggested) == (not own), (law, params)
        assert ("profile.accel_fraction" in params) == (law == "trapezoid")
        Case.model_validate(data)
    # with objective torque the cycle time is elastic_optimal's input again
    space = {"profile.law": ["elastic_optimal"], "profile.objective": ["torque"],
             "profile.cycle_time": {"low": 0.3, "high": 0.45}}
    for data, params, _ in _draw(_case(space=space), 5):
        assert "profile.cycle_time" in params and data["profile"]["objective"] == "torque"


def test_a_base_law_parameter_is_dropped_for_another_law():
    data = yaml.safe_load(open(ELASTIC))
    data["profile"]["ocp_intervals"] = 50
    data["optimize"]["space"] = {"profile.law": ["poly7", "elastic_optimal"],
                                 "profile.cycle_time": {"low": 0.3, "high": 0.45}}
    case = Case.model_validate(data)
    draws = _draw(case, 12)
    assert {d["profile"]["law"] for d, _, _ in draws} == {"poly7", "elastic_optimal"}
    for d, params, _ in draws:
        Case.model_validate(d)  # poly7 takes no ocp_intervals: dropped, not a pruned trial
        assert d["profile"].get("ocp_intervals") == (50 if d["profile"]["law"] == "elastic_optimal" else None)
        again = design_data(case, params)  # best.yaml is made the same way
        assert Case.model_validate(again).profile == Case.model_validate(d).profile
    assert apply_params(problem.base_data(case), {"profile.law": "poly7"})["profile"].get("ocp_intervals") is None


def test_best_yaml_of_a_law_that_drops_a_base_key():
    from adeptsim.study.optimize_results import TrialRow

    data = yaml.safe_load(open(ELASTIC))
    data["profile"]["ocp_intervals"] = 50
    case = Case.model_validate(data)
    row = TrialRow(3, "COMPLETE", {"profile.law": "poly7", "profile.cycle_time": 0.3}, _fake(
        {"path": {"blend": {"type": "lame", "e": 0.025}}, "profile": {"law": "poly7", "cycle_time": 0.3}}), [], [0.3])
    best = yaml.safe_load(best_case_yaml(case, row))
    assert best["profile"]["law"] == "poly7" and best["profile"].get("ocp_intervals") is None


# ---- bad input: a law that needs motors in a case without them ---------------------------------


def _no_motors(workdir, law_choices, name="nomotors.yaml"):
    data = yaml.safe_load(open("cases/optimize/adept_6kg_elastic.yaml"))
    data["robot"].pop("motors")
    data["profile"] = {"law": "poly7", "cycle_time": 0.43}
    data["optimize"]["space"]["profile.law"] = law_choices
    p = workdir / name
    p.write_text(yaml.safe_dump(data))
    return p


@pytest.mark.parametrize("laws, needle", [(["poly7", "elastic_optimal"], "elastic_optimal"),
                                          (["time_optimal"], "time_optimal")])
@pytest.mark.parametrize("extra", [[], ["--out", "o"], ["--scheduler", "tcp://127.0.0.1:9"]])
def test_a_motor_law_without_motors_is_refused_before_anything_is_written(workdir, runner, fake, laws, needle, extra):
    case_file = _no_motors(workdir, laws)
    before = sorted(p.name for p in workdir.iterdir())
    res = cli(runner, "optimize", case_file, "--no-figures", *extra)
    assert failed_cleanly(res, "optimize.space", "robot.motors", needle)
    assert sorted(p.name for p in workdir.iterdir()) == before and not fake


def test_a_motor_law_without_motors_in_the_api_too(tmp_path):
    from adeptsim.errors import InputError

    data = yaml.safe_load(open(ELASTIC))
    data["robot"].pop("motors")
    data["profile"]["law"] = "poly7"   # a base law that needs no motors: the space is what is refused
    with pytest.raises(InputError, match="optimize.space: profile.law elastic_optimal needs robot.motors"):
        run(Case.model_validate(data), tmp_path / "o", figures=False)
    assert not (tmp_path / "o").exists()


# ---- a real study ----------------------------------------------------------------------------------


@pytest.mark.slow
def test_real_elastic_study_is_no_slower_than_its_start_and_reproduces(workdir, runner):
    res = cli(runner, "optimize", "cases/optimize/adept_6kg_elastic.yaml", "--no-figures", "--json", "--out", "o",
              "--set", "optimize.trials=3", "--set", "profile.ocp_intervals=50")
    assert res.exit_code == 0, res.stderr
    s = json.loads(res.stdout)
    start, best = s["start"], s["best"]
    assert s["n_trials"] == 3 and start["trial"] == 0 and start["feasible"], s
    assert start["params"] == START
    assert best["metrics"]["total_time"] <= start["metrics"]["total_time"]
    assert best["metrics"]["max_torque"] <= 63.0 and best["metrics"]["settled"] == 1.0
    sim = cli(runner, "simulate", "o/best.yaml", "--json")
    assert sim.exit_code == 0, sim.stderr
    m = json.loads(sim.stdout)
    b = best["metrics"]
    assert m["cycle_time_s"] == b["cycle_time"]  # the law's own t_f, to the digit
    assert max(m["max_torque_nm"]) == b["max_torque"] and m["residual_vibration_m"] == b["residual_vibration"]
    assert b["total_time"] == m["cycle_time_s"] + m["settling_time_s"]
