"""``optimize``: the case section, the search space, the conditional keys, constraints and the
Pareto front (fast: no simulation here; tests/test_optimize_study.py runs studies)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.special import fresnel

from adeptsim.errors import InputError
from adeptsim.spec import Case, load_case
from adeptsim.study import optimize_problem as problem
from optimize_helpers import draw
from adeptsim.study.optimize_results import THESIS_LAWS, THESIS_PATHS, front, thesis_designs
from adeptsim.spec.space import check_space as _check_space, resolve_key as _resolve_key
from adeptsim.study.optimize_space import overrides_of


def check_space(space):
    return _check_space(space, Case)


def resolve_key(key):
    return _resolve_key(key, Case)

CASE = str(Path(__file__).resolve().parents[1] / "cases" / "optimize" / "adept_6kg.yaml")


def _case(space=None, **over) -> Case:
    data = yaml.safe_load(open(CASE))
    if space is not None:
        data["optimize"]["space"] = space
    data["optimize"].update(over)
    return Case.model_validate(data)


def _draw(case, n=40, seed=1):
    """n designs ``(data, params)`` drawn by a seeded random sampler, None where pruned."""
    return [None if d is None else d[:2] for d in draw(case, n, seed)]


def test_acceptance_case_loads_and_the_section_is_optional():
    c = load_case(CASE)
    assert c.optimize.objectives == ["total_time"] and c.optimize.trials == 300
    assert c.optimize.constraints.max_torque_nm == 63.0 and c.optimize.constraints.settled
    assert load_case("cases/thesis/set2.yaml").optimize is None


def test_optimize_section_enters_no_other_stage_identity():
    from adeptsim.pipeline import identity

    with_opt = load_case(CASE)
    without = Case.model_validate({k: v for k, v in with_opt.model_dump(mode="json").items() if k != "optimize"})
    other = load_case(CASE, ["optimize.trials=7", "optimize.seed=3"])
    for st in ("path", "profile", "ik", "simulate"):
        assert identity(st, with_opt) == identity(st, without) == identity(st, other), st


@pytest.mark.parametrize("override, needle", [
    ("optimize.space={path.blend.f: [1]}", "unknown key 'path.blend.f'"),
    ("optimize.space={profile.law: [poly9]}", "'poly9' is not allowed"),
    ("optimize.space={profile.cycle_time: {low: 0.5, high: 0.2}}", "low = 0.5 > high = 0.2"),
    ("optimize.space={profile.law: {low: 0.1, high: 0.2}}", "a range needs a numeric key"),
    ("optimize.space={path: [1]}", "is a section"),
    ("optimize.space={name: [a]}", "cannot be searched"),
    ("optimize.space={profile.cycle_time: {low: -1, high: 1, log: true}}", "log range needs low > 0"),
    ("optimize.space={profile.cycle_time: 0.3}", "list of choices or a range"),
    ("optimize.objectives=[speed]", "optimize.objectives"),
    ("optimize.objectives=[total_time, total_time]", "repeat"),
    ("optimize.constraints={max_torque: 3}", "optimize.constraints.max_torque"),
])
def test_bad_sections_name_the_field(override, needle):
    with pytest.raises(InputError) as exc:
        load_case(CASE, [override])
    assert needle in str(exc.value) and "\n" not in str(exc.value)


def test_schema_keys_are_read_not_hard_coded():
    # every leaf of the schema resolves, a section does not
    assert resolve_key("robot.proximal.diameter").annotation is float
    dims = check_space({"payload": {"low": 1.0, "high": 6.0}, "path.blend.type": ["lame", "polar"]})
    assert dims[0].choices is None and dims[1].choices == ("lame", "polar")
    with pytest.raises(ValueError, match="unknown key"):
        check_space({"profile.shaperx.type": ["zv"]})


def test_polar_designs_are_symmetric_and_clothoids_respect_the_ratio_limit():
    k_star = (lambda s, c: c / s)(*fresnel(1.0))  # C(pi/2)/S(pi/2) in the thesis's normalisation, eq. 3.12
    draws = [d for d in _draw(_case(), n=80) if d is not None]
    types = {data["path"]["blend"]["type"] for data, _ in draws}
    assert types == {"lame", "clothoid", "polar"}
    for data, params in draws:
        b = data["path"]["blend"]
        if b["type"] == "polar":
            assert b["d"] == b["e"] and params["path.blend.e"] == params["path.blend.d"]
        if b["type"] == "clothoid":
            assert 1 / k_star < b["e"] / b["d"] < k_star
        Case.model_validate(data)  # every drawn design is a valid case


def test_keys_are_sampled_only_where_they_apply():
    draws = [d for d in _draw(_case(), n=60) if d is not None]
    for data, params in draws:
        law = data["profile"]["law"]
        assert ("profile.accel_fraction" in params) == (law == "trapezoid"), (law, params)
        assert ("path.blend.degree" in params) == (data["path"]["blend"]["type"] == "lame")
        lo, hi = 0.25, 0.45
        assert lo <= data["profile"]["cycle_time"] <= hi


def test_overrides_reproduce_the_params_exactly():
    draws = [d for d in _draw(_case(), n=10) if d is not None]
    for data, params in draws:
        again = load_case(CASE, overrides_of(params))
        for key, value in params.items():
            node = again.model_dump(mode="json")
            for part in key.split("."):
                node = node[part]
            assert node == value, key


def test_constraint_violations_follow_the_limits():
    c = _case(constraints={"max_torque_nm": 50.0, "max_joint_rate_rad_s": 10.0, "min_transmission": 0.5,
                           "settled": True})
    m = {"max_torque": 60.0, "max_joint_rate": 5.0, "min_transmission": 0.25, "settled": 0.0}
    assert problem.constraint_names(c.optimize.constraints) == [
        "max_torque_nm", "max_joint_rate_rad_s", "min_transmission", "settled"]
    # by hand: (60 - 50) / 50, (5 - 10) / 10, (0.5 - 0.25) / 0.5, 1 - settled
    assert problem.constraint_values(m, c.optimize.constraints) == pytest.approx([0.2, -0.5, 0.5, 1.0])
    m.update(max_torque=50.0, min_transmission=0.5, settled=1.0)
    assert all(v <= 0 for v in problem.constraint_values(m, c.optimize.constraints))


def test_front_is_the_set_of_non_dominated_points():
    rng = np.random.default_rng(3)
    pts = rng.random((60, 2)).tolist()
    idx = set(front(pts))
    for i, p in enumerate(pts):  # brute force: dominated by someone <=> not on the front
        dominated = any(q[0] <= p[0] and q[1] <= p[1] and q != p for q in pts)
        assert (i not in idx) == dominated
    # on a front sorted by the first coordinate the second decreases strictly
    f = sorted(pts[i] for i in idx)
    assert all(a[1] > b[1] for a, b in zip(f, f[1:]))


def test_problem_identity_changes_with_the_problem_not_with_trials_or_seed():
    a = load_case(CASE)
    assert problem.problem_identity(a) == problem.problem_identity(load_case(CASE, ["optimize.trials=5", "optimize.seed=9"]))
    assert problem.problem_identity(a) != problem.problem_identity(load_case(CASE, ["optimize.space={profile.law: [poly7]}"]))
    assert problem.problem_identity(a) != problem.problem_identity(load_case(CASE, ["payload=5.0"]))
    assert problem.problem_identity(a) != problem.problem_identity(load_case(CASE, ["optimize.objectives=[total_time, max_torque]"]))


def test_thesis_designs_are_the_twelve_of_chapter_4():
    c = load_case(CASE)
    designs = thesis_designs(c)
    assert len(designs) == len(THESIS_PATHS) * len(THESIS_LAWS) == 12
    seen = set()
    for label, data in designs:
        case = Case.model_validate(data)
        assert case.path.blend.d == case.path.blend.e == 0.025
        assert case.profile.cycle_time == c.profile.cycle_time and case.payload == 6.0
        seen.add((case.path.blend.type, case.profile.law, case.profile.accel_fraction))
    assert len(seen) == 12 and ("clothoid", "trapezoid", 0.125) in seen


def test_total_time_charges_the_settling_time():
    """design_metrics on a stubbed evaluate: t_f + settling, or + the whole window when unsettled."""
    import adeptsim.study.evaluate as ev

    data = problem.base_data(load_case(CASE))
    calls = []

    def fake(d, stage="simulate", **kw):
        calls.append(stage)
        if stage == "simulate":
            return {"max_torque_nm": [10.0, 12.0], "settling_time_s": fake.ts, "residual_vibration_m": 1e-5,
                    "rms_accel_error_m_s2": 1.0, "max_deflection_m": 1e-4}
        if stage == "ik":
            return {"max_joint_rate_rad_s": [3.0, 4.0], "min_transmission": 0.6}
        return {"cycle_time_s": 0.43}

    mp = pytest.MonkeyPatch()
    mp.setattr(ev, "evaluate", fake)
    try:
        fake.ts = 0.05
        m = problem.design_metrics(data)
        # by hand: cycle 0.43 s + settling 0.05 s; the larger of the fake torques
        assert m["total_time"] == pytest.approx(0.48) and m["settled"] == 1.0 and m["max_torque"] == 12.0
        fake.ts = None  # not settled within simulation.hold_time = 0.2 s: 0.43 + 0.2 s
        m = problem.design_metrics(data)
        assert m["total_time"] == pytest.approx(0.63) and m["settled"] == 0.0 and math.isnan(m["settling_time"])
    finally:
        mp.undo()
    assert set(calls) == {"simulate", "ik", "profile"}


def test_every_law_and_shaper_of_the_schema_is_searchable():
    """The choices come from the schema: whatever laws and shapers it lists are accepted,
    and ``none`` (no shaper) where the shaper section is optional."""
    import typing

    from adeptsim.spec import ProfileSpec

    laws = list(typing.get_args(ProfileSpec.model_fields["law"].annotation))
    assert {"poly7", "trapezoid", "bangbang"} <= set(laws)
    check_space({"profile.law": laws})
    shaper_field = resolve_key("profile.shaper.type")  # the schema has an optional profile.shaper
    types = [v for v in typing.get_args(shaper_field.annotation)]
    assert {"zv", "zvd"} <= set(types), types
    dims = check_space({"profile.shaper.type": ["none"] + types})
    assert dims[0].optional_section == "profile.shaper"
    with pytest.raises(ValueError, match="not allowed"):
        check_space({"profile.law": ["none"]})  # profile.law is not in an optional section


def test_no_shaper_choice_leaves_the_section_out():
    space = {"profile.shaper.type": ["none", "zv"], "profile.cycle_time": {"low": 0.3, "high": 0.45}}
    draws = [d for d in _draw(_case(space), n=20) if d is not None]
    kinds = set()
    for data, params in draws:
        shaper = data["profile"]["shaper"]
        kinds.add(params["profile.shaper.type"])
        assert (shaper is None) == (params["profile.shaper.type"] == "none")
        assert shaper is None or shaper["type"] == "zv"
        Case.model_validate(data)
        again = load_case(CASE, overrides_of(params))  # the --set form of the same design
        assert (again.profile.shaper is None) == (shaper is None)
    assert kinds == {"none", "zv"}


def test_shaped_example_samples_law_limits_only_for_the_jerk_limited_law():
    shaped = Path(CASE).with_name("adept_6kg_shaped.yaml")
    case = load_case(shaped)
    draws = [d for d in _draw(case, n=30) if d is not None]
    assert {p["profile.law"] for _, p in draws} == {"poly7", "jerk_limited"}
    for data, params in draws:
        jl = data["profile"]["law"] == "jerk_limited"
        assert all((k in params) == jl for k in ("profile.max_speed", "profile.max_accel", "profile.max_jerk"))
        Case.model_validate(data)
