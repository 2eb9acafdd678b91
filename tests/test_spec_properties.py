"""Property tests of the case schema and the command line (issue 13, input half).

Arbitrary values (inf, nan, 0, negative, huge, wrong types) for every numeric case key, found
by walking the schema (so keys added later are drawn too), and arbitrary ``--set`` paths: the
command either succeeds or ends with exit code 2 and one ``error:`` line; never a traceback,
never a file outside ``outputs/``.  The hypothesis profile of ``conftest.py`` is derandomised.
Each example is cheap: ``path``/``profile`` in-process for the keys those stages read, the
schema (:func:`adeptsim.spec.load_case`, which every stage calls first) for the others, and
a few ``modal``/``ik`` runs.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
import typing
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import BaseModel

from adeptsim.cli import app
from adeptsim.errors import InputError
from adeptsim.spec import Case, load_case

# module-scoped fixtures: the module's tests run on one xdist worker (make test: --dist loadgroup)
pytestmark = pytest.mark.xdist_group("test_spec_properties")

REPO = Path(__file__).resolve().parents[1]
SET1 = REPO / "cases/thesis/set1.yaml"


def _models_in(annotation) -> list[type[BaseModel]]:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    return [m for a in typing.get_args(annotation) for m in _models_in(a)]


def _numeric(annotation) -> bool:
    if annotation in (float, int):
        return True
    if typing.get_origin(annotation) is typing.Literal:
        return False
    return any(_numeric(a) for a in typing.get_args(annotation))


def numeric_keys(model: type[BaseModel] = Case, prefix: str = "") -> list[str]:
    """Every dotted key of the schema that holds a number (or a tuple of numbers)."""
    out = []
    for name, info in model.model_fields.items():
        subs = _models_in(info.annotation)
        if subs:
            for sub in subs:
                out += numeric_keys(sub, f"{prefix}{name}.")
        elif _numeric(info.annotation):
            out.append(prefix + name)
    return sorted(set(out))


KEYS = numeric_keys()
CHEAP_STAGE_SECTIONS = ("path.", "profile.", "sampling.")  # read by path/profile: run them


def yaml_number(x: float) -> str:
    if math.isnan(x):
        return ".nan"
    if math.isinf(x):
        return ".inf" if x > 0 else "-.inf"
    return repr(x)


SPECIAL = ["0", "-0.0", "-1", "1", "2", "3", "0.5", ".inf", "-.inf", ".nan", "1e30", "1.0e30", "-1e30",
           "1e-300", "1e400", "1e6", "1e9", "10", "100", "true", "null", "'3'", "abc", "[1, 2]", "[.nan, 1]",
           "[1e30, 0]", "{a: 1}", "[]"]
SCALAR = st.one_of(
    st.sampled_from(SPECIAL),
    st.floats(allow_nan=True, allow_infinity=True).map(yaml_number),
    st.floats(min_value=-2.0, max_value=2.0).map(yaml_number),  # plausible magnitudes
    st.integers(min_value=-10**20, max_value=10**20).map(str),
)
PAIR = st.tuples(st.floats(allow_nan=True, allow_infinity=True), st.floats(min_value=-1, max_value=1)).map(
    lambda p: f"[{yaml_number(p[0])}, {yaml_number(p[1])}]")
VALUE = st.one_of(SCALAR, PAIR)


@pytest.fixture(scope="module")
def runner():
    from typer.testing import CliRunner

    return CliRunner()


def check_clean(res) -> None:
    """Success, or exit 2 with one error line; never a traceback."""
    assert res.exception is None or isinstance(res.exception, SystemExit), repr(res.exception)
    assert res.exit_code in (0, 2), (res.exit_code, res.stderr, repr(res.exception))
    assert "Traceback" not in res.stderr
    if res.exit_code == 2:
        errors = [ln for ln in res.stderr.strip().splitlines() if "error:" in ln]
        assert len(errors) == 1 and res.stderr.strip().splitlines()[-1] == errors[0], res.stderr


def files_outside_outputs(root: Path) -> list[Path]:
    return [p for p in root.rglob("*") if p.is_file() and p.name != "case.yaml"
            and "outputs" not in p.relative_to(root).parts]


def run_in_scratch(runner, *args: str):
    """Run the CLI in a fresh folder holding case.yaml; check that nothing lands outside outputs/."""
    cwd = os.getcwd()
    with tempfile.TemporaryDirectory() as tmp:
        try:
            os.chdir(tmp)
            shutil.copy(SET1, "case.yaml")
            res = runner.invoke(app, list(args))
            check_clean(res)
            assert files_outside_outputs(Path(tmp)) == []
        finally:
            os.chdir(cwd)
    return res


def test_the_walk_finds_the_numeric_keys():
    for key in ("robot.youngs_modulus", "robot.proximal.length", "payload", "gravity", "path.pick",
                "path.blend.degree", "profile.cycle_time", "sampling.rate", "simulation.hold_time",
                "ik.singularity_margin"):
        assert key in KEYS, key


@settings(max_examples=60)
@given(key=st.sampled_from(KEYS), value=VALUE)
def test_any_value_of_any_numeric_key(runner, key, value):
    override = f"{key}={value}"
    if key.startswith(CHEAP_STAGE_SECTIONS):
        run_in_scratch(runner, "profile", "case.yaml", "--set", override, "--json")
        return
    try:
        case = load_case(SET1, [override])
    except InputError as exc:
        msg = str(exc)
        assert "\n" not in msg and msg.startswith(str(SET1)), msg
        assert key in msg or key.split(".")[0] in msg or "--set" in msg, msg
    else:
        for v in case.model_dump().values():  # every number that passed is finite
            _all_finite(v)


def _all_finite(v) -> None:
    if isinstance(v, float):
        assert math.isfinite(v)
    elif isinstance(v, dict):
        for x in v.values():
            _all_finite(x)
    elif isinstance(v, (list, tuple)):
        for x in v:
            _all_finite(x)


KEY_PART = st.text(alphabet="abcdefghijklmnopqrstuvwxyz_.-0 ", min_size=0, max_size=12)
KNOWN_PART = st.sampled_from(["robot", "proximal", "distal", "path", "blend", "profile", "sampling",
                              "simulation", "ik", "name", "payload", "gravity", "length", "rate", "type"])
SET_PATH = st.lists(st.one_of(KNOWN_PART, KEY_PART), min_size=1, max_size=4).map(".".join)
ANY_TEXT = st.one_of(VALUE, st.text(max_size=20))


@settings(max_examples=30)
@given(path=SET_PATH, value=ANY_TEXT, with_equals=st.booleans())
def test_any_set_path(runner, path, value, with_equals):
    override = f"{path}={value}" if with_equals else path
    run_in_scratch(runner, "path", "case.yaml", "--set", override)


@settings(max_examples=6)
@given(key=st.sampled_from(["robot.youngs_modulus", "robot.density", "payload", "robot.proximal.diameter",
                            "robot.distal.length", "robot.base_offset"]),
       factor=st.sampled_from([0.0, 1e-3, 0.5, 2.0, 1e3, -1.0]))
def test_modal_with_scaled_robot_keys(runner, key, factor):
    base = load_case(SET1)
    node = base.model_dump()
    for part in key.split("."):
        node = node[part]
    run_in_scratch(runner, "modal", "case.yaml", "--set", f"{key}={yaml_number(node * factor)}", "--json")


@settings(max_examples=4)
@given(pick=st.tuples(st.sampled_from([-0.3, -0.175, 0.0, 0.4]), st.sampled_from([0.0, 0.25, 0.325, 0.7])))
def test_ik_with_any_pick_point(runner, pick):
    run_in_scratch(runner, "ik", "case.yaml", "--set", f"path.pick=[{pick[0]}, {pick[1]}]", "--json")


@settings(max_examples=30)
@given(values=st.dictionaries(st.sampled_from(KEYS), VALUE, min_size=2, max_size=6))
def test_a_case_file_of_arbitrary_numbers(tmp_path_factory, values):
    """Several keys at once, written in the file (not --set): one line naming the file."""
    import yaml

    data: dict = {"name": "x"}
    for key, text in values.items():
        node = data
        parts = key.split(".")
        for p in parts[:-1]:
            node = node.setdefault(p, {})
        node[parts[-1]] = yaml.safe_load(text)
    path = tmp_path_factory.mktemp("case") / "c.yaml"
    path.write_text(yaml.safe_dump(data))
    try:
        load_case(path)
    except InputError as exc:
        msg = str(exc)
        assert "\n" not in msg and msg.startswith(str(path)) and "[+" not in msg, msg


def test_the_schema_defaults_are_the_core_defaults():
    """One place for each default: the case schema's robot is the core's default Robot (Table 2.2)."""
    from adeptsim.robot import Robot
    from adeptsim.spec import RobotSpec

    assert RobotSpec().to_core() == Robot()
    assert Robot().proximal.length == 0.24 and Robot().distal.length == 0.38079  # Table 2.2
    assert Robot().density == 2710.0 and Robot().youngs_modulus == 70.0e9 and Robot().base_offset == 0.1
    r = Robot()
    assert r.link_mass(r.proximal) == pytest.approx(0.6258, abs=1e-4)  # Table 2.2, m_1
    assert r.link_mass(r.distal) == pytest.approx(0.9928, abs=1e-4)  # Table 2.2, m_2


# Numbers that are thresholds the user sets on results, not inputs of the model: any finite
# positive value is meaningful, so they have no upper bound.
UNBOUNDED_ALLOWED = {("ConstraintsSpec", "max_torque_nm"), ("ConstraintsSpec", "max_joint_rate_rad_s")}


def _numbers_in(prop: dict) -> list[dict]:
    if prop.get("type") in ("number", "integer") and "enum" not in prop:
        return [prop]
    out = []
    for k in ("anyOf", "oneOf", "allOf", "prefixItems"):
        for q in prop.get(k, []):
            out += _numbers_in(q)
    if isinstance(prop.get("items"), dict):
        out += _numbers_in(prop["items"])
    return out


def test_every_number_of_the_schema_has_a_range():
    """Each numeric field, also one added later, states a lower and an upper bound (the
    physically meaningful range that keeps every stage's arrays and matrices sane)."""
    schema = Case.model_json_schema()
    missing = []
    for model, spec in [*schema["$defs"].items(), ("Case", schema)]:
        for field, prop in spec.get("properties", {}).items():
            for q in _numbers_in(prop):
                lo = "minimum" in q or "exclusiveMinimum" in q
                hi = "maximum" in q or "exclusiveMaximum" in q
                if not (lo and hi) and (model, field) not in UNBOUNDED_ALLOWED:
                    missing.append(f"{model}.{field}")
    assert missing == [], f"numeric fields without a range (Field(ge=..., le=...)): {missing}"
