"""Expansion and checks of sweep files (no case is run)."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
import yaml

from adeptsim.errors import InputError
from adeptsim.spec import parse_override
from adeptsim.spec.sweep import check_key
from adeptsim.study.sweep import read_sweep as load_sweep

REPO = Path(__file__).resolve().parents[1]
SET2 = str(REPO / "cases" / "thesis" / "set2.yaml")


def write(tmp_path: Path, data: dict, name: str = "s.yaml") -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data))
    return p


def values(case) -> dict:
    """The overrides of a case parsed back as --set parses them."""
    return {".".join(k): v for k, v in map(parse_override, case.overrides)}


def test_grid_is_the_product_and_overrides_round_trip(tmp_path):
    grid = {"payload": [0.1, 2.0, 6.0], "profile.law": ["poly7", "bangbang"]}
    sw = load_sweep(write(tmp_path, {"base": SET2, "grid": grid}))
    assert sw.stage == "simulate" and sw.key_names == ["payload", "profile.law"]
    got = [tuple(values(c).values()) for c in sw.cases]
    assert got == list(itertools.product(*grid.values()))
    assert [c.index for c in sw.cases] == list(range(6))
    assert sw.base_data["name"] == "set2"


def test_zip_pairs_and_grid_with_zip(tmp_path):
    z = {"profile.cycle_time": [0.3, 0.43], "simulation.damping_ratio": [0.0, 0.01]}
    sw = load_sweep(write(tmp_path, {"base": SET2, "zip": z}))
    assert [values(c) for c in sw.cases] == [{"profile.cycle_time": 0.3, "simulation.damping_ratio": 0.0},
                                             {"profile.cycle_time": 0.43, "simulation.damping_ratio": 0.01}]
    sw = load_sweep(write(tmp_path, {"base": SET2, "grid": {"payload": [1.0, 2.0, 3.0]}, "zip": z}))
    assert len(sw.cases) == 6
    pairs = {(v["payload"], v["profile.cycle_time"], v["simulation.damping_ratio"]) for v in map(values, sw.cases)}
    assert pairs == {(p, t, d) for p in (1.0, 2.0, 3.0) for t, d in ((0.3, 0.0), (0.43, 0.01))}


def test_random_draws_within_the_space_and_repeat_with_the_seed(tmp_path):
    space = {"payload": {"low": 0.1, "high": 6.0}, "simulation.damping_ratio": {"low": 1e-3, "high": 1e-1, "log": True},
             "profile.law": {"choices": ["poly7", "bangbang"]}}
    s1 = load_sweep(write(tmp_path, {"base": SET2, "random": {"n": 400, "seed": 3, "space": space}}))
    s1b = load_sweep(write(tmp_path, {"base": SET2, "random": {"n": 400, "seed": 3, "space": space}}, "b.yaml"))
    s2 = load_sweep(write(tmp_path, {"base": SET2, "random": {"n": 400, "seed": 4, "space": space}}, "c.yaml"))
    v1 = [values(c) for c in s1.cases]
    assert v1 == [values(c) for c in s1b.cases] != [values(c) for c in s2.cases]
    p = np.array([v["payload"] for v in v1])
    z = np.array([v["simulation.damping_ratio"] for v in v1])
    assert p.min() >= 0.1 and p.max() <= 6.0 and abs(p.mean() - 3.05) < 0.3   # uniform: mean (low+high)/2
    assert z.min() >= 1e-3 and z.max() <= 1e-1
    assert abs(np.median(np.log10(z)) + 2.0) < 0.15                            # log-uniform: median at 10^-2
    assert {v["profile.law"] for v in v1} == {"poly7", "bangbang"}


def test_overrides_csv_one_case_a_row(tmp_path):
    (tmp_path / "more.csv").write_text("payload,profile.law\n0.5,poly7\n,bangbang\n")
    sw = load_sweep(write(tmp_path, {"base": SET2, "overrides_csv": "more.csv"}))
    assert [values(c) for c in sw.cases] == [{"payload": 0.5, "profile.law": "poly7"}, {"profile.law": "bangbang"}]


def test_base_relative_to_the_sweep_file_and_inline_case(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "c.yaml").write_text("name: mine\npayload: 2.0\n")
    sw = load_sweep(write(tmp_path / "sub", {"base": "c.yaml", "grid": {"payload": [1.0]}}))
    assert sw.base_data == {"name": "mine", "payload": 2.0}
    sw = load_sweep(write(tmp_path, {"case": {"name": "inline"}, "stage": "modal", "grid": {"payload": [1.0]}}))
    assert sw.base_data == {"name": "inline"} and sw.stage == "modal"


def test_case_id_depends_on_what_makes_the_result(tmp_path):
    sw = load_sweep(write(tmp_path, {"base": SET2, "grid": {"payload": [1.0, 2.0]}}))
    a, b = sw.cases
    base = sw.base_data
    assert a.case_id(base, "simulate", {}) == a.case_id(dict(base), "simulate", {})
    ids = {a.case_id(base, "simulate", {}), b.case_id(base, "simulate", {}), a.case_id(base, "modal", {}),
           a.case_id(base, "simulate", {"nonlinear": True}), a.case_id({**base, "payload": 1.0}, "simulate", {})}
    assert len(ids) == 5


@pytest.mark.parametrize("key", ["payload", "profile.cycle_time", "path.blend.type", "robot.proximal.diameter",
                                 "simulation.damping_ratio"])
def test_known_keys(key):
    check_key(key)


@pytest.mark.parametrize("key, needle", [("payloads", "unknown key 'payloads'"),
                                         ("profile.cycle_tim", "unknown key 'cycle_tim' in profile"),
                                         ("payload.mass", "'payload' is a value"),
                                         ("robot..density", "not a dotted case key")])
def test_unknown_keys(key, needle):
    with pytest.raises(ValueError, match=needle):
        check_key(key)


BAD = [
    ({"base": SET2, "grid": {"payload": [1.0], "profile.lawz": ["poly7"]}}, "grid.profile.lawz"),
    ({"base": SET2, "zip": {"payload": [1.0, 2.0], "profile.cycle_time": [0.3]}}, "equal lengths"),
    ({"base": SET2, "grid": {"payload": [1.0]}, "random": {"n": 2, "space": {"payload": {"low": 0, "high": 1}}}},
     "grid with zip"),
    ({"base": SET2}, "got: none"),
    ({"base": SET2, "grid": {"payload": []}}, "non-empty list"),
    ({"base": SET2, "grid": {"payload": 1.0}}, "non-empty list"),
    ({"base": SET2, "grid": {"payload": [1.0]}, "zip": {"payload": [2.0]}}, "also a grid key"),
    ({"base": SET2, "grids": {"payload": [1.0]}}, "grids: unknown key"),
    ({"base": "nowhere.yaml", "grid": {"payload": [1.0]}}, "base: file not found"),
    ({"base": SET2, "case": {"name": "x"}, "grid": {"payload": [1.0]}}, "exactly one of"),
    ({"base": SET2, "stage": "simulat", "grid": {"payload": [1.0]}}, "unknown stage"),
    ({"base": SET2, "options": {"nonlinearr": True}, "grid": {"payload": [1.0]}}, "options"),
    ({"base": SET2, "random": {"n": 0, "space": {"payload": {"low": 0, "high": 1}}}}, "random.n"),
    ({"base": SET2, "random": {"n": 2, "space": {"payload": {"low": 1, "high": 0}}}}, "low < high"),
    ({"base": SET2, "random": {"n": 2, "space": {"payload": {"low": 0, "high": 1, "log": True}}}}, "> 0 with log"),
    ({"base": SET2, "overrides_csv": "missing.csv"}, "overrides_csv: file not found"),
]


@pytest.mark.parametrize("data, needle", BAD)
def test_bad_sweep_files_name_the_file_and_the_field(tmp_path, data, needle):
    p = write(tmp_path, data)
    with pytest.raises(InputError) as exc:
        load_sweep(p)
    msg = str(exc.value)
    assert needle in msg and str(p) in msg and "\n" not in msg


def test_bad_csv_column(tmp_path):
    (tmp_path / "m.csv").write_text("payload,profile.lawz\n1,poly7\n")
    with pytest.raises(InputError, match="column 'profile.lawz'"):
        load_sweep(write(tmp_path, {"base": SET2, "overrides_csv": "m.csv"}))
