"""The numerical core raises InputError on its own parameter names; the stage layer maps them to
the case keys in one table (adeptsim.stages.keys), applied where a stage's ``run`` is called."""

import ast
import re
import typing
from pathlib import Path

import pytest
from pydantic import BaseModel

from adeptsim.errors import InputError
from adeptsim.stages.keys import KEYS, case_error, case_key

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "adeptsim"
CASE = ROOT / "cases" / "thesis" / "set1.yaml"
#: The numerical core: no I/O, no case keys.
CORE = ("dynamics", "profile", "path", "model", "fe", "kinematics", "trajectory.py", "spectral.py")
SECTIONS = ("path.", "profile.", "robot.", "simulation.", "sampling.", "optimize.", "sweep.", "control.")
#: A string that reads as a dotted case key of one of those sections (a field passed to a helper).
_KEY = re.compile(r"(%s)[A-Za-z_{}.]*" % "|".join(re.escape(s) for s in SECTIONS))


def _core_files() -> list[Path]:
    files = []
    for name in CORE:
        p = SRC / name
        files += sorted(p.rglob("*.py")) if p.is_dir() else [p]
    return files


def _field_texts(node: ast.expr) -> list[str]:
    """The literal texts an InputError field expression can take (each branch of ``a if c else
    b``, the constant parts of an f-string)."""
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return [node.value]
    if isinstance(node, ast.JoinedStr):
        return ["".join(v.value if isinstance(v, ast.Constant) else "{}" for v in node.values)]
    if isinstance(node, ast.IfExp):
        return _field_texts(node.body) + _field_texts(node.orelse)
    return []


def case_keys_in(source: str, filename: str = "<core>") -> tuple[int, list[str]]:
    """``(n, offenders)``: the number of ``InputError(...)`` calls in ``source`` and, as
    ``file:line: text``, every InputError field that starts with a case section and every string
    argument of any call that is a dotted case key (a field handed to a helper such as
    ``_check_ray("path.blend.d", ...)`` or ``number(x, "simulation.dt")``)."""
    n, bad = 0, []
    for node in ast.walk(ast.parse(source, filename)):
        if not isinstance(node, ast.Call):
            continue
        fn = node.func
        name = fn.id if isinstance(fn, ast.Name) else fn.attr if isinstance(fn, ast.Attribute) else ""
        args = list(node.args) + [k.value for k in node.keywords]
        if name == "InputError":
            n += 1
            field = node.args[0] if node.args else next((k.value for k in node.keywords if k.arg == "field"), None)
            for text in _field_texts(field) if field is not None else []:
                if text.startswith(SECTIONS):
                    bad.append(f"{filename}:{node.lineno}: InputError field {text!r}")
            args = args[1:]  # the message may name the key the user is to change
        for a in args:
            if isinstance(a, ast.Constant) and isinstance(a.value, str) and _KEY.fullmatch(a.value):
                bad.append(f"{filename}:{node.lineno}: {name}({a.value!r}, ...)")
    return n, bad


def test_the_checker_finds_case_keys():
    """The walk below would see a case key in every form the core used to write one."""
    src = '''
def f(key, d, m, zeta):
    raise InputError("profile.cycle_time", "cycle_time = 0")
    raise InputError(f"robot.motors.{key}", "x")
    raise InputError("profile.max_speed" if m is None else "profile.max_accel", "x")
    raise InputError(field="sampling.rate", message="x")
    _check_ray("path.blend.d", "d", d)
    raise InputError("cycle_time", "needs profile.cycle_time > 0")
    raise InputError("damping_ratio", f"damping = {zeta}")
'''
    n, bad = case_keys_in(src)
    assert n == 6
    assert [b.split(": ", 1)[1] for b in bad] == [
        "InputError field 'profile.cycle_time'", "InputError field 'robot.motors.{}'",
        "InputError field 'profile.max_speed'", "InputError field 'profile.max_accel'",
        "InputError field 'sampling.rate'", "_check_ray('path.blend.d', ...)"]


def test_the_core_raises_on_its_own_parameter_names():
    total, bad = 0, []
    for f in _core_files():
        n, b = case_keys_in(f.read_text(), str(f.relative_to(ROOT)))
        total, bad = total + n, bad + b
    assert total > 80  # the walk saw the core's InputErrors (106 when this was written)
    assert not bad, "the core names case keys:\n" + "\n".join(bad)


# ---- the table -------------------------------------------------------------------------------------

def _is_case_key(key: str) -> bool:
    """``key`` is a dotted field of the case schema (:class:`adeptsim.spec.Case`)."""
    from adeptsim.spec import Case

    model = Case
    for i, part in enumerate(key.split(".")):
        if model is None or part not in model.model_fields:
            return False
        ann = model.model_fields[part].annotation
        options = typing.get_args(ann) or (ann,)
        model = next((a for a in options if isinstance(a, type) and issubclass(a, BaseModel)), None)
    return True


def test_every_stage_has_a_table_of_real_case_keys():
    from adeptsim.pipeline import STAGES

    assert set(STAGES) <= set(KEYS)
    for stage, table in KEYS.items():
        for core, key in table.items():
            assert not core.startswith(SECTIONS), (stage, core)
            assert key.startswith(SECTIONS) and _is_case_key(key), (stage, core, key)
    assert not _is_case_key("profile.shaper.dampin") and not _is_case_key("robot.motors.max_torque.x")


def test_core_errors_get_their_case_keys():
    """Real errors of the core, mapped as the store maps them: field and text as the user reads them."""
    from adeptsim.path import build_cycle
    from adeptsim.profile import get_law, get_shaper
    from adeptsim.trajectory import sample_trajectory

    path, law = build_cycle(), get_law("poly7")
    cases = [
        (lambda: sample_trajectory(path, law, 0.0, 1000.0), "cycle_time", "profile", "profile.cycle_time"),
        (lambda: sample_trajectory(path, law, 0.3, -1.0), "rate", "profile", "sampling.rate"),
        (lambda: build_cycle(lift=0.0), "lift", "path", "path.lift"),
        (lambda: build_cycle(blend="polar", d=0.025, e=0.02), "e", "path", "path.blend.e"),
        (lambda: build_cycle(blend="lame", degree=1.5), "degree", "path", "path.blend.degree"),
        (lambda: get_shaper("zvdd"), "shaper", "profile", "profile.shaper.type"),
        (lambda: get_shaper("zv", 1.5), "damping_ratio", "profile", "profile.shaper.damping_ratio"),
        (lambda: get_law("trapezoid", accel_fraction=0.7), "accel_fraction", "profile", "profile.accel_fraction"),
    ]
    for call, core, stage, key in cases:
        with pytest.raises(InputError) as info:
            call()
        exc = info.value
        assert exc.field == core
        mapped = case_error(stage, exc)
        assert (mapped.field, mapped.message) == (key, exc.message)
        assert str(mapped) == f"{key}: {exc.message}"
    # one core name, the case key of the stage that passed the value
    assert case_key("simulate", "damping_ratio") == "simulation.damping_ratio"
    assert case_key("profile", "damping_ratio") == "profile.shaper.damping_ratio"
    # the motor limits of a law designed under them
    assert case_key("profile", "motors.max_torque") == "robot.motors.max_torque"
    assert case_key("profile", "max_speed") == "profile.max_speed"


def test_errors_already_on_a_case_key_or_an_option_are_left_alone():
    for field in ("profile.shaper.modes", "--torques", "payload", "gravity", ""):
        exc = InputError(field, "x")
        assert case_error("profile", exc) is exc and case_error("simulate", exc) is exc
    exc = InputError("cycle_time", "x")
    assert case_error("no-such-stage", exc) is exc


def test_a_stage_run_reports_the_case_key(tmp_path):
    """Through the store, as the CLI and the studies run a stage: a clothoid whose e the spec
    accepts but the core refuses is reported on ``path.blend.e``, and nothing is written."""
    from adeptsim.store import run_stage
    from adeptsim.spec import load_case

    case = load_case(CASE, ["path.blend.type=clothoid", "path.blend.e=0.05"])
    with pytest.raises(InputError) as info:
        run_stage("path", case, root=tmp_path)
    assert info.value.field == "path.blend.e" and "largest admissible e" in info.value.message
    assert isinstance(info.value.__cause__, InputError) and info.value.__cause__.field == "e"
    assert not [p for p in tmp_path.rglob("*") if p.is_file()]
