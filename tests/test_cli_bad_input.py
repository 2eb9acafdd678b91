"""Every kind of bad input, through the command line in a process of its own (issue 13, input half).

Each case runs in a fresh folder holding a copy of ``cases/`` and must end with exit code 2,
exactly one line on stderr (``adeptsim: error: ...``, with the expected words), no traceback,
and no new file anywhere in the folder (so none under ``outputs/``).  Each case uses the
cheapest stage that shows its error.  Each runs the console script's entry point in a process
forked for it from a zygote that imported ``adeptsim.cli`` once (``tests/cli_zygote.py``: a
separate process per input, without 64 interpreter start-ups); one case also runs through the
installed ``adeptsim`` command, and the interrupts at start-up (exit 130 and the interrupt
line) run as real subprocesses, since they test the start-up itself.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

# module-scoped fixtures: the module's tests run on one xdist worker (make test: --dist loadgroup)
pytestmark = pytest.mark.xdist_group("test_cli_bad_input")

REPO = Path(__file__).resolve().parents[1]
SET1 = "cases/thesis/set1.yaml"
BAD = "bad.yaml"


def adeptsim_cmd() -> list[str]:
    """The installed console script (next to this interpreter, else on PATH), else the entry point."""
    here = Path(sys.executable).with_name("adeptsim")
    if here.exists():
        return [str(here)]
    found = shutil.which("adeptsim")
    if found:
        return [found]
    return [sys.executable, "-c", "from adeptsim.cli import main; main()"]


@pytest.fixture
def folder(tmp_path):
    shutil.copytree(REPO / "cases", tmp_path / "cases")
    (tmp_path / "afile").write_text("a file, not a folder\n")
    return tmp_path


def files_in(folder: Path) -> set[Path]:
    return {p.relative_to(folder) for p in folder.rglob("*") if p.is_file()}


def run_cli(folder: Path, args: list[str], timeout: float = 120) -> subprocess.CompletedProcess:
    """The installed ``adeptsim`` command in a subprocess."""
    env = dict(os.environ, COLUMNS="200")
    return subprocess.run(adeptsim_cmd() + args, cwd=folder, capture_output=True, text=True,
                          timeout=timeout, env=env)


@pytest.fixture(scope="module")
def zygote():
    proc = subprocess.Popen([sys.executable, str(REPO / "tests" / "cli_zygote.py")], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True)
    yield proc
    proc.stdin.close()
    proc.wait(timeout=60)


def run_forked(zygote, folder: Path, args: list[str], scratch: Path) -> subprocess.CompletedProcess:
    """``adeptsim ARGS`` in a process forked from the zygote (module docstring)."""
    out, err = scratch / "stdout", scratch / "stderr"
    zygote.stdin.write(json.dumps({"cwd": str(folder), "args": args, "out": str(out), "err": str(err),
                                   "env": {"COLUMNS": "200"}}) + "\n")
    zygote.stdin.flush()
    code = json.loads(zygote.stdout.readline())["code"]
    return subprocess.CompletedProcess(args, code, out.read_text(), err.read_text())


def sets(*overrides: str) -> list[str]:
    return [a for o in overrides for a in ("--set", o)]


# (id, YAML text of bad.yaml or None, arguments, words the error line must hold)
CASES = [
    # ---- non-finite or absurd numbers (crashed, or passed the up-front check, before issue 13)
    ("youngs-inf", None, ["path", SET1, *sets("robot.youngs_modulus=.inf")],
     ["set1.yaml (--set robot.youngs_modulus=.inf)", "robot.youngs_modulus", "finite"]),
    ("youngs-inf-modal", None, ["modal", SET1, *sets("robot.youngs_modulus=.inf")],
     ["(--set robot.youngs_modulus=.inf)", "robot.youngs_modulus"]),
    ("density-inf", None, ["path", SET1, *sets("robot.density=.inf")], ["robot.density", "finite"]),
    ("density-tiny", None, ["path", SET1, *sets("robot.density=1e-300")], ["robot.density", "greater than"]),
    ("payload-huge", None, ["path", SET1, *sets("payload=1e30")],
     ["set1.yaml (--set payload=1e30): payload", "less than or equal to 1000"]),
    ("payload-inf", None, ["path", SET1, *sets("payload=.inf")], ["(--set payload=.inf)", "payload", "finite"]),
    ("payload-negative", None, ["path", SET1, *sets("payload=-0.5")], ["set1.yaml", "payload"]),
    ("gravity-nan", None, ["path", SET1, *sets("gravity=[.nan, 9.81]")], ["gravity.0", "finite"]),
    ("traverse-huge", None, ["path", SET1, *sets("path.traverse=1e6")], ["path.traverse", "10"]),
    ("cycle-time-huge", None, ["path", SET1, *sets("profile.cycle_time=1e6")], ["profile.cycle_time", "3600"]),
    ("rate-huge", None, ["path", SET1, *sets("sampling.rate=1e9")], ["sampling.rate"]),
    ("rate-inf", None, ["path", SET1, *sets("sampling.rate=.inf")], ["(--set sampling.rate=.inf)", "sampling.rate"]),
    ("rate-too-low", None, ["path", SET1, *sets("sampling.rate=10")],
     ["(--set sampling.rate=10)", "sampling.rate", "greater than or equal to 1000"]),
    ("too-few-samples", None, ["path", SET1, *sets("profile.cycle_time=0.001")],
     ["(--set profile.cycle_time=0.001)", "sampling.rate x profile.cycle_time", "at least 100"]),
    ("too-many-samples", None, ["path", SET1, *sets("sampling.rate=2e6")],
     ["(--set sampling.rate=2e6)", "time samples", "at most 500000", "lower sampling.rate"]),
    ("settle-time-inf", None, ["path", SET1, *sets("simulation.hold_time=.inf")],
     ["(--set simulation.hold_time=.inf)", "simulation.hold_time"]),
    ("settle-band-zero", None, ["path", SET1, *sets("simulation.settle_band=0")], ["simulation.settle_band"]),
    ("damping-above-one", None, ["path", SET1, *sets("simulation.damping_ratio=1.5")], ["simulation.damping_ratio"]),
    ("margin-one", None, ["path", SET1, *sets("ik.singularity_margin=1")], ["ik.singularity_margin"]),
    ("boolean-number", "name: x\npayload: yes\n", ["path", BAD], ["bad.yaml: payload", "boolean"]),
    ("modal-load-inf", None, ["modal", SET1, "--load", "inf,0"], ["--load", "finite"]),
    ("modal-tool-mass-inf", None, ["modal", SET1, "--payload", "inf"], ["--payload", "1000 kg"]),
    ("modal-point-nan", None, ["modal", SET1, "--point", "nan,0.3"], ["--point", "finite"]),
    # ---- outputs that cannot be written: refused before any computation
    ("output-under-proc", None, ["path", SET1, "-o", "/proc/x.h5"], ["-o /proc/x.h5", "cannot write"]),
    ("output-read-only-fs", None, ["path", SET1, "-o", "/sys/x.h5"], ["-o /sys/x.h5", "cannot write"]),
    ("output-under-a-file", None, ["path", SET1, "-o", "afile/x.h5"], ["afile", "not a folder"]),
    ("collect-csv-under-proc", None, ["collect", "cases", "--csv", "/proc/t.csv"], ["--csv /proc/t.csv", "cannot write"]),
    ("report-out-under-proc", None, ["report", SET1, "--out", "/proc/rep"], ["--out /proc/rep", "cannot write"]),
    ("report-out-is-a-file", None, ["report", SET1, "--out", "afile"], ["--out afile", "is a file"]),
    # ---- case names: one safe path component
    ("name-dotdot", "name: ..\n", ["path", BAD], ["bad.yaml: name", "'..'"]),
    ("name-dot", "name: .\n", ["path", BAD], ["bad.yaml: name", "'.'"]),
    ("name-slash", "name: a/b\n", ["path", BAD], ["bad.yaml: name", "pattern"]),
    ("name-dotdot-set", None, ["path", SET1, *sets("name=..")], ["(--set name=..)", "name"]),
    # ---- partial sections, typos, duplicate keys
    ("typo-next-to-partial", "name: x\nrobot: {proximal: {length: 0.3, diamter: 0.03}}\n", ["path", BAD],
     ["bad.yaml: robot.proximal.diamter", "unknown key"]),
    ("every-error-listed", "name: x\npayload: -1\nrobot: {colour: red}\n", ["path", BAD],
     ["payload: Input should be greater than or equal to 0", "robot.colour: unknown key"]),
    ("duplicate-key", "name: x\npayload: 1\npayload: 2\n", ["path", BAD],
     ["bad.yaml", "duplicate key 'payload'", "lines 2 and 3"]),
    ("duplicate-nested-key", "name: x\nrobot:\n  density: 1000\n  density: 2000\n", ["path", BAD],
     ["duplicate key 'density'", "lines 3 and 4"]),
    ("duplicate-key-in-set", None, ["path", SET1, *sets("robot={density: 1000, density: 2000}")],
     ["--set robot", "duplicate key 'density'"]),
    # ---- kinds that already ended cleanly (tests/test_cli_foundation.py, test_cli_stages.py, test_cli_simulate.py)
    ("unknown-key", "name: x\nrobot: {colour: red}\n", ["path", BAD], ["robot.colour", "unknown key"]),
    ("wrong-type", "name: x\npayload: heavy\n", ["path", BAD], ["payload", "valid number"]),
    ("negative-length", "name: x\nrobot: {proximal: {length: -0.2}}\n", ["path", BAD], ["robot.proximal.length"]),
    ("zero-traverse", "name: x\npath: {traverse: 0}\n", ["path", BAD], ["path.traverse", "greater than 0"]),
    ("polar-asymmetric", "name: x\npath: {blend: {type: polar, d: 0.025, e: 0.02}}\n", ["path", BAD],
     ["path", "must be equal"]),
    ("blend-d-above-lift", "name: x\npath: {blend: {d: 0.03}}\n", ["path", BAD], ["path", "exceeds lift"]),
    ("blend-e-above-half-traverse", "name: x\npath: {blend: {e: 0.2}}\n", ["path", BAD], ["path", "traverse"]),
    ("unknown-blend", "name: x\npath: {blend: {type: spline}}\n", ["path", BAD], ["path.blend.type", "lame"]),
    ("clothoid-past-ratio", "name: x\npath: {blend: {type: clothoid, d: 0.025, e: 0.05}}\n", ["path", BAD],
     ["bad.yaml: path.blend.e", "largest admissible e"]),
    ("clothoid-past-ratio-set", None, ["path", SET1, *sets("path.blend.type=clothoid", "path.blend.e=0.05")],
     ["set1.yaml (--set path.blend.e=0.05): path.blend.e", "largest admissible e"]),
    ("accel-fraction-too-big", "name: x\nprofile: {law: trapezoid, accel_fraction: 0.7}\n", ["path", BAD],
     ["profile.accel_fraction", "0.5"]),
    ("negative-set", None, ["path", SET1, *sets("path.blend.d=-1")], ["(--set path.blend.d=-1)", "path.blend.d"]),
    ("set-without-equals", None, ["path", SET1, *sets("nonsense")], ["--set", "dotted.key=value"]),
    ("set-into-a-value", None, ["path", SET1, *sets("name.first=3")], ["name", "not a section"]),
    ("malformed-yaml", "name: x\npath:\n  blend: {type: lame\n", ["path", BAD], ["malformed YAML", "line"]),
    ("not-a-mapping", "- just\n- a list\n", ["path", BAD], ["mapping"]),
    ("missing-case-file", None, ["path", "nope.yaml"], ["nope.yaml", "not found"]),
    ("case-is-a-folder", None, ["path", "cases"], ["cases", "is a folder"]),
    ("corrupt-upstream", None, ["profile", SET1, "--path", "afile"], ["afile"]),
    ("refuse-foreign-output", None, ["path", SET1, "-o", "afile"], ["afile", "refusing to overwrite"]),
    ("modal-point-outside", None, ["modal", SET1, "--point", "0.9,0.1"], ["--point 0.9,0.1", "outside the workspace"]),
    ("modal-point-not-numbers", None, ["modal", SET1, "--point", "abc"], ["--point", "two comma-separated numbers"]),
    ("modal-tool-mass-negative", None, ["modal", SET1, "--payload", "-1"], ["--payload", ">= 0"]),
    ("modal-grid-and-along", None, ["modal", SET1, "--grid", "10", "--along"], ["at most one"]),
    ("torques-without-direct", None, ["simulate", SET1, "--torques", "afile"], ["--torques", "--direct"]),
    ("collect-unknown-stage", None, ["collect", "cases", "--stage", "nope"], ["--stage", "unknown stage"]),
]


def _check_bad_input(res, folder, before, needles):
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2, (res.returncode, res.stderr)
    assert "Traceback" not in res.stderr
    assert len(lines) == 1 and lines[0].startswith("adeptsim: error: "), lines
    for n in needles:
        assert n in lines[0], (n, lines[0])
    assert "[+" not in lines[0]  # every error listed, none hidden
    assert files_in(folder) == before, files_in(folder) - before
    assert not (folder / "outputs").exists() or not any(p.is_file() for p in (folder / "outputs").rglob("*"))


@pytest.mark.parametrize("text,args,needles", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input_ends_in_one_line_exit_2_and_no_file(folder, zygote, tmp_path_factory, text, args, needles):
    if text is not None:
        (folder / BAD).write_text(text)
    before = files_in(folder)
    _check_bad_input(run_forked(zygote, folder, args, tmp_path_factory.mktemp("io")), folder, before, needles)


@pytest.mark.parametrize("case", [CASES[0], CASES[-1]], ids=[CASES[0][0], CASES[-1][0]])
def test_the_installed_command_fails_the_same_way(folder, case):
    _, text, args, needles = case
    if text is not None:
        (folder / BAD).write_text(text)
    before = files_in(folder)
    _check_bad_input(run_cli(folder, args), folder, before, needles)


def test_a_partial_section_keeps_the_other_defaults(folder):
    """``robot: {proximal: {length: 0.3}}`` and ``--set robot.proximal.length=0.3`` are valid and equal."""
    from adeptsim.spec import load_case

    (folder / BAD).write_text("name: x\nrobot: {proximal: {length: 0.3}}\n")
    a = load_case(folder / BAD)
    b = load_case(folder / "cases/thesis/set1.yaml", ["robot.proximal.length=0.3"])
    assert a.robot.proximal.length == b.robot.proximal.length == 0.3
    assert a.robot.proximal.diameter == b.robot.proximal.diameter == 0.035  # Table 2.2
    assert a.robot.distal == b.robot.distal


# ---- Ctrl-C at start-up ------------------------------------------------------------------------

# A module finder that raises KeyboardInterrupt when MODULE is first imported: an interrupt at
# that moment of the start-up, deterministically.
_INTERRUPT_AT_IMPORT = """
import sys
MODULE = sys.argv.pop(1)
class Interrupt:
    def find_spec(self, name, path=None, target=None):
        if name == MODULE:
            raise KeyboardInterrupt
sys.meta_path.insert(0, Interrupt())
from adeptsim.cli import main
main()
"""


@pytest.mark.parametrize("module,args", [
    ("typer", ["path", SET1]),                       # while adeptsim.cli is imported
    ("adeptsim.pipeline", ["path", SET1]),           # a command's imports, before its error handling
    ("yaml", ["path", SET1]),                        # loading the case
    ("adeptsim.report.build", ["report", SET1, "--out", "rep"]),
])
def test_ctrl_c_during_start_up_ends_like_a_later_interrupt(folder, module, args):
    before = files_in(folder)
    res = subprocess.run([sys.executable, "-c", _INTERRUPT_AT_IMPORT, module, *args], cwd=folder,
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 130, (res.returncode, res.stderr)
    assert "Traceback" not in res.stderr
    assert res.stderr.strip().splitlines()[-1] == "adeptsim: interrupted; no artefact written"
    assert files_in(folder) == before


def test_a_real_sigint_after_start_up_leaves_no_artefact(folder):
    proc = subprocess.Popen(adeptsim_cmd() + ["simulate", SET1], cwd=folder, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,  # SIGINT at its default, as from a terminal
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 60
    # wait until the command has started working (the upstream stages log on stderr)
    while time.monotonic() < deadline and proc.poll() is None and not (folder / "outputs").exists():
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert "Traceback" not in err
    # the simulation takes seconds after its upstream stages wrote outputs/: the signal lands in
    # it (a run that finished first would check nothing, so it fails here)
    assert proc.returncode == 130, (proc.returncode, err)
    assert err.strip().splitlines()[-1] == "adeptsim: interrupted; no artefact written"
    assert not list((folder / "outputs").rglob("simulate*.h5"))


def test_an_interrupt_that_lands_in_a_finalizer_is_raised_again_not_lost():
    """A Ctrl-C during a weakref callback cannot propagate there (Python prints "Exception
    ignored in ..." and carries on); the console script's hook raises it again in the main flow."""
    import weakref

    from adeptsim.cli import guards

    import signal

    seen = []
    previous = sys.unraisablehook
    sys.unraisablehook = guards._redeliver_interrupts(seen.append)
    # the console script's own SIGINT handler (an earlier test in this worker process, e.g. a
    # Dask cluster, may have installed another one, which interrupt_main would call instead)
    handler = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        class Obj:
            pass

        def callback(_):
            raise KeyboardInterrupt

        obj = Obj()
        ref = weakref.ref(obj, callback)  # noqa: F841 (kept alive so that its callback runs)
        with pytest.raises(KeyboardInterrupt):
            del obj  # the callback raises inside the finalizer: unraisable
            t0 = time.monotonic()
            while time.monotonic() - t0 < 30:  # raised again here, ~10 ms later
                time.sleep(0.001)
    finally:
        sys.unraisablehook = previous
        signal.signal(signal.SIGINT, handler)
    assert seen == []  # not reported as an ignored exception
