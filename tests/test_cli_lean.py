"""Lean start (issue 9 item 2): each subcommand imports only what it uses.

Each check runs the command in a fresh interpreter (a subprocess) and reads ``sys.modules``
at its end, so that nothing imported by the test session leaks in.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SET1 = REPO / "cases" / "thesis" / "set1.yaml"
#: Modules that must not load where they are not used (seconds of import between them).
HEAVY = ("scipy.signal", "matplotlib", "optuna", "dask", "distributed", "toppra", "ruckig", "exudyn")

_PROBE = f"""
import json, sys
sys.argv = ["adeptsim", *json.loads(sys.argv[1])]
from adeptsim.cli import main
try:
    main()
except SystemExit:
    pass
finally:
    sys.stdout.flush()
    mods = {{m for m in {list(HEAVY) + ["numpy", "scipy", "h5py", "pydantic", "rich"]!r} if m in sys.modules}}
    sys.stderr.write("\\nLOADED " + json.dumps(sorted(mods)) + "\\n")
"""


def loaded(args: list[str], cwd: Path) -> set[str]:
    """The heavy modules loaded by ``adeptsim ARGS`` (run in ``cwd``); the command must succeed."""
    res = subprocess.run([sys.executable, "-c", _PROBE, json.dumps([str(a) for a in args])], cwd=cwd,
                         capture_output=True, text=True, timeout=120)
    line = [ln for ln in res.stderr.splitlines() if ln.startswith("LOADED ")]
    assert line, res.stderr
    assert "error:" not in res.stderr and "Traceback" not in res.stderr, res.stderr
    return set(json.loads(line[-1][len("LOADED "):]))


def test_help_loads_no_numerics(tmp_path):
    mods = loaded(["--help"], tmp_path)
    # --help needs typer alone: not even numpy, pydantic or rich (plain help)
    assert mods == set(), mods


@pytest.mark.parametrize("args", [["--version"], ["schema"], ["simulate", "--help"], ["plot", "--help"]])
def test_light_commands_load_no_heavy_module(tmp_path, args):
    assert not loaded(args, tmp_path) & set(HEAVY)


@pytest.mark.parametrize("stage", ["path", "profile"])
def test_path_and_profile_load_no_heavy_module(tmp_path, stage):
    mods = loaded([stage, SET1], tmp_path)
    assert {"numpy", "h5py", "pydantic"} <= mods  # the stage did run
    assert not mods & set(HEAVY), mods & set(HEAVY)
    assert (tmp_path / "outputs" / "set1" / f"{stage}.h5").is_file()


@pytest.mark.parametrize("stage", ["ik", "modal"])
def test_numeric_stages_load_no_plotting_or_study_module(tmp_path, stage):
    mods = loaded([stage, SET1], tmp_path)
    assert not mods & set(HEAVY), mods & set(HEAVY)


@pytest.mark.slow
def test_simulate_loads_no_plotting_or_study_module(tmp_path):
    mods = loaded(["simulate", SET1], tmp_path)
    assert not mods & set(HEAVY), mods & set(HEAVY)


@pytest.mark.slow  # a whole report with figures in a subprocess (make test-slow)
def test_the_probe_sees_matplotlib_where_a_figure_is_drawn(tmp_path):
    # positive control: `plot` must load matplotlib, so the probe would catch a leak elsewhere
    loaded(["path", SET1], tmp_path)
    mods = loaded(["plot", tmp_path / "outputs" / "set1" / "path.h5"], tmp_path)
    assert "matplotlib" in mods
    assert (tmp_path / "outputs" / "set1" / "path.png").is_file()


def test_lean_command_prints_the_same_help_as_the_full_app(capsys):
    """``adeptsim`` builds only the subcommand on its command line (``cli.command_for``); the
    top-level help (other commands listed from their docstrings) and a subcommand's help must
    read exactly as Typer's full build of the app prints them."""
    import typer.main

    from adeptsim.cli import app, command_for

    def run(command, args):
        try:
            command.main(args, prog_name="adeptsim", standalone_mode=True)
            code = 0
        except SystemExit as exc:
            code = exc.code
        out = capsys.readouterr()
        return code, out.out, out.err

    for args in (["--help"], [], ["simulate", "--help"], ["sweep", "--help"], ["nosuch"]):
        full = run(typer.main.get_command(app), args)
        lean = run(command_for(args), args)
        assert lean == full, args
    assert "No such command 'nosuch'" in lean[2]
