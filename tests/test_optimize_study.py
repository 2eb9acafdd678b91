"""``adeptsim optimize`` studies: resume after an interrupt, determinism, outputs, bad input
(exit 2, no artefact, the study database untouched), and one real study whose ``best.yaml``
``adeptsim simulate`` reproduces to the digit.

The study-mechanics tests replace the simulation by a closed-form stand-in (``_fake``) so
that they run in well under a second per trial; the physics of a trial is the ``simulate``
stage's and is tested there.  The last test runs the real engine.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

import optuna
import pytest
import yaml

from adeptsim.spec import load_case
from adeptsim.study import optimize as opt
from adeptsim.study import optimize_problem as problem
from adeptsim.study.optimize_run import run
from cli_helpers import failed_cleanly
from cli_helpers import run as cli

# module-scoped fixtures: the module's tests run on one xdist worker (make test: --dist loadgroup)
pytestmark = pytest.mark.xdist_group("test_optimize_study")

SPACE = {"profile.law": ["poly7", "bangbang"], "profile.cycle_time": {"low": 0.3, "high": 0.45},
         "path.blend.e": {"low": 0.01, "high": 0.17}}


def _fake(data: dict) -> dict:
    """Closed-form stand-in for the simulation: torque ~ 1/t_f^2, less with a wider blend."""
    t_f = data["profile"]["cycle_time"]
    e = data["path"]["blend"]["e"]
    k = 1.0 if data["profile"]["law"] == "poly7" else 0.6
    tau = 40.0 * k * (0.43 / t_f) ** 2 * (1.0 + 0.01 / e)
    return {"total_time": t_f, "cycle_time": t_f, "settling_time": 0.0, "settled": 1.0, "max_torque": tau,
            "max_torque_left": tau, "max_torque_right": tau * 0.9, "residual_vibration": 1e-6,
            "rms_accel_error": 1.0, "max_deflection": 1e-5, "max_joint_rate": 8.0, "min_transmission": 0.6}


@pytest.fixture
def case_file(workdir):
    data = yaml.safe_load(open("cases/optimize/adept_6kg.yaml"))
    data["optimize"]["space"] = SPACE
    data["optimize"]["trials"] = 6
    p = workdir / "small.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


@pytest.fixture
def fake(monkeypatch):
    calls = []

    def f(data):
        calls.append(data)
        return _fake(data)

    monkeypatch.setattr(problem, "design_metrics", f)
    return calls


def _params(db: Path, name="adept_6kg"):
    st = optuna.load_study(study_name=name, storage=f"sqlite:///{db}")
    return [(t.number, t.state.name, t.params) for t in st.trials]


def _sha(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


def test_resume_completes_the_requested_trials_without_repeating(case_file, fake, tmp_path):
    case = load_case(case_file)
    out = tmp_path / "o"

    def interrupting(data):
        if len(fake) == 3:
            raise KeyboardInterrupt
        fake.append(data)
        return _fake(data)

    mp = pytest.MonkeyPatch()
    mp.setattr(problem, "design_metrics", interrupting)
    with pytest.raises(KeyboardInterrupt):
        run(case, out, figures=False)
    mp.undo()
    first = _params(out / "study.db")
    done = [(n, p) for n, s, p in first if s == "COMPLETE"]
    assert len(done) == 3 and first[-1][1] == "FAIL"  # the interrupted trial
    assert not (out / "optimize.h5").exists()  # nothing but the study until a run finishes
    n_before = len(fake)
    summary = run(case, out, figures=False)
    after = _params(out / "study.db")
    assert summary["n_trials"] == 6 and sum(s == "COMPLETE" for _, s, _ in after) == 6
    assert len(fake) - n_before == 3  # only the missing trials were evaluated
    assert [(n, p) for n, s, p in after if n < 3] == done  # the finished ones are kept as they were
    again = run(case, out, figures=False)  # nothing left to do
    assert len(fake) - n_before == 3 and again["n_trials"] == 6


def test_same_seed_same_trials_and_best(case_file, fake, tmp_path):
    case = load_case(case_file)
    a, b = run(case, tmp_path / "a", figures=False), run(case, tmp_path / "b", figures=False)
    pa, pb = _params(tmp_path / "a" / "study.db"), _params(tmp_path / "b" / "study.db")
    assert pa == pb and a["best"] == b["best"]
    assert (tmp_path / "a" / "best.yaml").read_text() == (tmp_path / "b" / "best.yaml").read_text()
    c = run(load_case(case_file, ["optimize.seed=1"]), tmp_path / "c", figures=False)
    assert _params(tmp_path / "c" / "study.db") != pa and c["n_trials"] == 6


def test_outputs_record_every_trial_and_the_front(case_file, fake, tmp_path):
    from adeptsim.artifacts import read_artifact

    case = load_case(case_file, ["optimize.objectives=[total_time, max_torque]",
                                 "optimize.constraints={max_torque_nm: 80.0}"])
    s = run(case, tmp_path / "o", figures=False)
    art = read_artifact(tmp_path / "o" / "optimize.h5", "optimize")
    assert list(art["trials/number"]) == list(range(6))
    tf = art["trials/params/profile.cycle_time"]
    assert [m["max_torque"] for m in map(_fake, [_design(case, p) for p in _trial_params(art)])] == \
        pytest.approx(list(art["trials/metrics/max_torque"]))
    feas = art["trials/metrics/max_torque"] <= 80.0
    assert s["n_feasible"] == int(feas.sum()) == int(art["trials/feasible"].sum())
    # the front: feasible, mutually non-dominated, and every other feasible trial dominated by one
    pts = {p["trial"]: (p["objectives"]["total_time"], p["objectives"]["max_torque"]) for p in s["pareto"]}
    for i in range(6):
        if not feas[i]:
            assert i not in pts
            continue
        q = (tf[i], art["trials/metrics/max_torque"][i])
        dominated = any(a <= q[0] and b <= q[1] and (a, b) != q for a, b in pts.values())
        assert dominated != (i in pts)
    rows = (tmp_path / "o" / "pareto.csv").read_text().splitlines()
    assert len(rows) == 1 + len(pts) and rows[0].startswith("trial,")
    best = yaml.safe_load((tmp_path / "o" / "best.yaml").read_text())
    assert "optimize" not in best and best["profile"]["cycle_time"] == s["best"]["params"]["profile.cycle_time"]


def _trial_params(art):
    keys = [k.split("trials/params/")[1] for k in art.datasets if k.startswith("trials/params/")]
    for i in range(len(art["trials/number"])):
        out = {}
        for k in keys:
            v = art[f"trials/params/{k}"][i]
            v = v.decode() if isinstance(v, bytes) else v
            if not (isinstance(v, float) and math.isnan(v)) and v != "":
                out[k] = float(v) if not isinstance(v, str) else v
        yield out


def _design(case, params):
    from adeptsim.study.optimize_results import design_data

    return design_data(case, params)


# ---- bad input: one line, exit 2, no artefact, the study untouched ----------------------------


@pytest.mark.parametrize("args, needle", [
    (["--set", "optimize.space={path.blend.f: [1]}"], "unknown key 'path.blend.f'"),
    (["--set", "optimize.space={profile.cycle_time: {low: 0.5, high: 0.2}}"], "low = 0.5 > high = 0.2"),
    (["--set", "optimize.objectives=[speed]"], "optimize.objectives"),
    (["--set", "optimize.constraints={peak: 1}"], "optimize.constraints.peak"),
    (["--storage", "sqlite:////no/such/folder/s.db"], "--storage"),
    (["--storage", "nosuchdialect://x/y"], "--storage"),
])
def test_bad_input_exits_2_without_artefacts(case_file, runner, fake, args, needle, workdir):
    res = cli(runner, "optimize", case_file, "--no-figures", *args)
    assert failed_cleanly(res, needle)
    assert not (workdir / "outputs").exists() and not fake


def test_case_without_optimize_section(runner, workdir):
    res = cli(runner, "optimize", "cases/thesis/set2.yaml")
    assert failed_cleanly(res, "no optimize section")


def test_study_with_another_space_is_refused_untouched(case_file, runner, fake, workdir):
    db = workdir / "shared.db"
    res = cli(runner, "optimize", case_file, "--no-figures", "--storage", f"sqlite:///{db}", "--out", "o1", "--json")
    assert res.exit_code == 0, res.stderr
    out = json.loads(res.stdout)
    assert set(out) >= {"best", "n_trials", "n_feasible", "pareto"} and out["n_trials"] == 6
    before, n = _sha(db), len(fake)
    res = cli(runner, "optimize", case_file, "--no-figures", "--storage", f"sqlite:///{db}", "--out", "o2",
              "--set", "optimize.space={profile.cycle_time: {low: 0.3, high: 0.4}}")
    assert failed_cleanly(res, "another problem")
    assert _sha(db) == before and len(fake) == n and not (workdir / "o2").exists()


def test_a_users_best_yaml_is_not_overwritten(case_file, runner, fake, workdir):
    (workdir / "o").mkdir()
    (workdir / "o" / "best.yaml").write_text("name: mine\n")
    res = cli(runner, "optimize", case_file, "--no-figures", "--out", "o")
    assert failed_cleanly(res, "best.yaml")
    assert (workdir / "o" / "best.yaml").read_text() == "name: mine\n" and not (workdir / "o" / "study.db").exists()


# ---- one real study ---------------------------------------------------------------------------


@pytest.mark.slow
def test_real_study_best_yaml_reproduces_with_simulate(workdir, runner):
    data = yaml.safe_load(open("cases/optimize/adept_6kg.yaml"))
    data["optimize"].update(space={"profile.cycle_time": {"low": 0.42, "high": 0.46}}, trials=2, constraints={})
    data["simulation"]["hold_time"] = 0.05
    (workdir / "real.yaml").write_text(yaml.safe_dump(data))
    res = cli(runner, "optimize", "real.yaml", "--no-figures", "--json")
    assert res.exit_code == 0, res.stderr
    s = json.loads(res.stdout)
    assert s["n_trials"] == 2 and s["best"] is not None
    sim = cli(runner, "simulate", "outputs/adept_6kg/best.yaml", "--json")
    assert sim.exit_code == 0, sim.stderr
    m = json.loads(sim.stdout)
    best = s["best"]["metrics"]
    assert max(m["max_torque_nm"]) == best["max_torque"]  # to the digit
    assert m["residual_vibration_m"] == best["residual_vibration"]
    assert m["rms_accel_error_m_s2"] == best["rms_accel_error"]
    t_s = m["settling_time_s"]
    assert best["total_time"] == best["cycle_time"] + (t_s if t_s is not None else 0.05)
    # the fastest feasible design is the fast end of the (total time, peak torque) front
    assert best["total_time"] == min(p["metrics"]["total_time"] for p in s["pareto"])


def test_more_trials_by_set_extend_the_same_study(case_file, runner, fake, workdir):
    for n in (3, 5):
        res = cli(runner, "optimize", case_file, "--no-figures", "--json", "--set", f"optimize.trials={n}")
        assert res.exit_code == 0, res.stderr
        assert json.loads(res.stdout)["n_trials"] == n
    assert len(fake) == 5  # the three of the first run were not repeated
    assert [p.name for p in (workdir / "outputs").iterdir()] == ["adept_6kg"]


# ---- trials on a Dask cluster (ask and tell) ---------------------------------------------------


@pytest.fixture(scope="module")
def thread_client():
    """A Dask cluster inside this process (threads): the monkeypatched stand-in applies on it."""
    from distributed import Client

    with Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None) as client:
        yield client


def test_cluster_trials_record_what_a_sequential_trial_records_and_resume(case_file, fake, tmp_path, thread_client):
    """The ask-and-tell loop on a Dask cluster: every trial's values and attributes are those
    of its parameters (closed form ``_fake``), the requested count is reached, and a larger
    count runs only the missing trials."""
    from adeptsim.study.optimize_cluster import run_trials_on_cluster

    case = load_case(case_file)
    url = f"sqlite:///{tmp_path / 'study.db'}"
    seen = []
    run_trials_on_cluster(case, opt.open_storage(url), "c", thread_client,
                          progress=lambda done, total, best: seen.append((done, total)))
    assert seen[0] == (0, 6) and seen[-1] == (6, 6)
    st = optuna.load_study(study_name="c", storage=url)
    trials = [t for t in st.trials if t.state.name == "COMPLETE"]
    assert len(trials) == 6 and len(fake) == 6
    for t in trials:
        m = _fake(_design(case, t.user_attrs["params"]))
        assert t.user_attrs["metrics"] == m and t.values == [m["total_time"]]
        assert t.user_attrs["constraints"] == problem.constraint_values(m, case.optimize.constraints)
    more = load_case(case_file, ["optimize.trials=8"])
    run_trials_on_cluster(more, opt.open_storage(url), "c", thread_client)
    assert len(fake) == 8 and opt.finished(optuna.load_study(study_name="c", storage=url)) == 8


def test_cluster_prunes_a_design_the_worker_cannot_evaluate(case_file, monkeypatch, tmp_path, thread_client):
    from adeptsim.errors import AdeptError
    from adeptsim.study.optimize_cluster import run_trials_on_cluster

    def refuse(data):
        if data["profile"]["law"] == "bangbang":
            raise AdeptError("the trajectory leaves the workspace (stand-in)")
        return _fake(data)

    monkeypatch.setattr(problem, "design_metrics", refuse)
    case = load_case(case_file)
    url = f"sqlite:///{tmp_path / 'study.db'}"
    run_trials_on_cluster(case, opt.open_storage(url), "c", thread_client)
    st = optuna.load_study(study_name="c", storage=url)
    assert len(st.trials) == 6
    for t in st.trials:
        pruned = t.user_attrs["params"]["profile.law"] == "bangbang"
        assert t.state.name == ("PRUNED" if pruned else "COMPLETE")
        if pruned:
            assert "stand-in" in t.user_attrs["reason"]


@pytest.mark.parametrize("args, needle", [
    (["--scheduler", "tcp://127.0.0.1:{port}", "--timeout", "1"], "cannot reach a Dask scheduler"),
    (["--workers", "2", "--jobs", "2"], "--jobs"),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:{port}"], "--workers"),
])
def test_cluster_bad_input_exits_2_without_artefacts(case_file, runner, fake, args, needle, workdir):
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    res = cli(runner, "optimize", case_file, "--no-figures", *[a.format(port=port) for a in args])
    assert failed_cleanly(res, needle)
    assert not (workdir / "outputs").exists() and not fake


@pytest.mark.slow
def test_trials_on_a_local_two_worker_cluster_equal_in_process_evaluations(workdir):
    """Three real trials on ``--workers 2`` (separate processes): each trial's metrics are
    those of the simulation of its parameters in this process, to the last digit."""
    data = yaml.safe_load(open("cases/optimize/adept_6kg.yaml"))
    data["optimize"].update(space={"profile.cycle_time": {"low": 0.42, "high": 0.46},
                                   "profile.law": ["poly7", "bangbang"]}, trials=3, constraints={})
    data["simulation"]["hold_time"] = 0.05
    (workdir / "real.yaml").write_text(yaml.safe_dump(data))
    case = load_case(workdir / "real.yaml")
    s = run(case, workdir / "o", figures=False, workers=2)
    assert s["n_trials"] == 3
    st = optuna.load_study(study_name="adept_6kg", storage=f"sqlite:///{workdir / 'o' / 'study.db'}")
    done = [t for t in st.trials if t.state.name == "COMPLETE"]
    assert len(done) == 3
    from adeptsim.study.evaluate import clear_cache

    clear_cache()
    for t in done:
        m = problem.design_metrics(_design(case, t.user_attrs["params"]))
        got = t.user_attrs["metrics"]
        assert set(got) == set(m)
        for k in m:
            assert got[k] == pytest.approx(m[k], rel=1e-12, nan_ok=True), k
        assert t.values == pytest.approx([m["total_time"]], rel=1e-12)
