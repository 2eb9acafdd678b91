"""The ``adeptsim`` command line (Typer).

Each subcommand is a thin wrapper: it parses options, loads and validates the case, calls the
stage through :mod:`adeptsim.pipeline` and maps typed errors to a one-line message on stderr
with exit code 2.  Results go to stdout (``--json``: one JSON object); logs go to stderr.

Start-up is lean: this module imports only typer and the standard library at import time;
each command imports the stages, numerics and plotting it uses inside its body (the stage
registry imports a stage's module on first use), and the console script builds only the
click command of the subcommand it runs (:func:`command_for`), so ``adeptsim --help`` costs
about what ``import typer`` costs (``tests/test_cli_lean.py``).
"""

from __future__ import annotations

from . import guards as _guards  # noqa: F401  (first: Ctrl-C during the imports below ends quietly)

import json
import math
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Any, Iterator, Optional

import typer

from .. import __version__
from ..errors import AdeptError, ArtifactError, InputError


def _print_version(value: bool) -> None:
    if value:
        typer.echo(f"adeptsim {__version__}")
        raise typer.Exit()


app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    # plain help: flags shown as flags (`--json`, not `--json <bool>`), and no rich import
    rich_markup_mode=None,
    help="Vibration-aware trajectory design for an elastic five-bar pick-and-place robot.\n\n"
    "Stages: path -> profile -> ik -> modal / simulate -> report.  Each stage writes one HDF5 "
    "artefact (default outputs/<case name>/<stage>.h5), computing the upstream stages whose inputs "
    "have no artefact yet and reusing the others; `adeptsim plot ARTEFACT` draws one.",
)


@app.callback()
def _main(
    version: Annotated[bool, typer.Option("--version", callback=_print_version, is_eager=True,
                                          help="print the adeptsim version and exit")] = False,
) -> None:
    """The options before the command (``--version``)."""


CaseArg = Annotated[Path, typer.Argument(help="case file (YAML); see `adeptsim schema`", metavar="CASE",
                                         show_default=False)]
SetOpt = Annotated[
    Optional[list[str]],
    typer.Option("--set", metavar="KEY=VALUE",
                 help="override a case key: dotted.key=value (value parsed as YAML); repeatable"),
]
OutOpt = Annotated[Optional[Path], typer.Option("-o", "--output", metavar="FILE",
                                                help="artefact file to write [default: outputs/<case>/<stage>.h5]")]
JsonOpt = Annotated[bool, typer.Option("--json", help="print one JSON object with the stage's metrics on stdout")]


def log(msg: str) -> None:
    """A log line on stderr."""
    typer.echo(f"adeptsim: {msg}", err=True)


def fail(msg: str) -> None:
    typer.echo(f"adeptsim: error: {msg}", err=True)
    raise typer.Exit(2)


@contextmanager
def user_errors(source: Path | None = None, sets: list[str] | None = None) -> Iterator[None]:
    """Map every user-facing error to a one-line message and exit code 2 (no traceback).

    An :class:`InputError` raised by the core names a case field; the case file is prefixed,
    with the ``--set`` override that gave the field's value when there is one (``sets``)."""
    try:
        yield
    except InputError as exc:
        from_case = exc.field and not exc.field.startswith("-") and source is not None
        if from_case:
            from ..spec import describe_source

            fail(f"{describe_source(source, sets, exc.field, exc.message)}: {exc}")
        fail(str(exc))
    except AdeptError as exc:
        fail(str(exc))
    except OSError as exc:  # the file system refused (a full disk, a read-only folder)
        from ..errors import os_error_message

        fail(f"cannot write or read a file: {os_error_message(exc)}")
    except KeyboardInterrupt:
        _guards.announce_interrupt()
        raise typer.Exit(_guards.EXIT_INTERRUPTED)


def emit(result_json: dict[str, Any], as_json: bool, target: Path) -> None:
    """The stage's metrics on stdout: one JSON object, or aligned lines with units."""
    if as_json:
        sys.stdout.write(json.dumps(result_json) + "\n")
        return
    from .human import format_metrics

    typer.echo(f"wrote {target}")
    for line in format_metrics(result_json):
        typer.echo(line)


def run_stage_cli(stage: str, case_file: Path, sets: list[str] | None, output: Path | None,
                  as_json: bool, explicit: dict[str, Path] | None = None, **options: Any) -> None:
    """Shared body of every stage subcommand."""
    from ..store import run_for_cli

    with user_errors(case_file, sets):
        _guards.check_outputs(output)
        art = run_for_cli(stage, case_file, sets or [], output, explicit, log=log, **options)
    if art.json.get("warning"):  # shown whenever the artefact is, computed or reused
        log(f"warning: {art.json['warning']}")
    emit(art.json if as_json else {k: v for k, v in art.json.items() if k != "warning"}, as_json, art.path)


@app.command("path")
def path_cmd(case: CaseArg, set_: SetOpt = None, output: OutOpt = None, as_json: JsonOpt = False) -> None:
    """Blend the Adept cycle (lift, traverse, lower) and store its arc-length parameterisation."""
    run_stage_cli("path", case, set_, output, as_json)


@app.command("profile")
def profile_cmd(
    case: CaseArg,
    set_: SetOpt = None,
    output: OutOpt = None,
    as_json: JsonOpt = False,
    path: Annotated[Optional[Path], typer.Option("--path", metavar="FILE", help="use this path artefact (checked against the case)")] = None,
) -> None:
    """Sample the motion law along the path: the task-space trajectory X(t), X'(t), X''(t)."""
    from .progress import ProgressBar

    with ProgressBar("profile") as bar:  # a law solved on the elastic model takes seconds
        run_stage_cli("profile", case, set_, output, as_json, {"path": path}, progress=bar)


@app.command("ik")
def ik_cmd(
    case: CaseArg,
    set_: SetOpt = None,
    output: OutOpt = None,
    as_json: JsonOpt = False,
    profile: Annotated[Optional[Path], typer.Option("--profile", metavar="FILE", help="use this profile artefact (checked against the case)")] = None,
    workspace: Annotated[bool, typer.Option("--workspace", help="instead: map the reachable region and singularity loci on a grid (workspace.h5)")] = False,
    grid: Annotated[int, typer.Option("--grid", min=11, max=2001, metavar="N", help="grid points per axis for --workspace")] = 201,
) -> None:
    """Rigid inverse kinematics of the trajectory: joint angles, rates, accelerations, conditioning, PSD."""
    if workspace:
        run_stage_cli("workspace", case, set_, output, as_json, grid=grid)
    else:
        run_stage_cli("ik", case, set_, output, as_json, {"profile": profile})


@app.command("simulate")
def simulate_cmd(
    case: CaseArg,
    set_: SetOpt = None,
    output: OutOpt = None,
    as_json: JsonOpt = False,
    direct: Annotated[bool, typer.Option("--direct", help="also feed the torques into the direct dynamic model (eq. 2.46)")] = False,
    torques: Annotated[Optional[Path], typer.Option("--torques", metavar="FILE", help="with --direct: torques to apply (CSV/NPY t,tau_l,tau_r or a simulate artefact) instead of the IDM's")] = None,
    nonlinear: Annotated[bool, typer.Option("--nonlinear", help="full nonlinear elastic terms instead of the linearisation about the rigid motion")] = False,
) -> None:
    """Inverse elastodynamic simulation of the cycle: torques, deflections, residual vibration."""
    from .progress import ProgressBar

    if torques is not None and not direct:
        with user_errors():
            raise InputError("--torques", "applies only with --direct")
    with ProgressBar("simulate") as bar:
        run_stage_cli("simulate", case, set_, output, as_json, direct=direct, torques=torques,
                      nonlinear=nonlinear, progress=bar)


def _pair(text: str, option: str) -> tuple[float, float]:
    try:
        a, b = (float(v) for v in text.split(","))
    except ValueError:
        raise InputError(option, f"'{text}' is not two comma-separated numbers, e.g. 0.35,0.3") from None
    if not (math.isfinite(a) and math.isfinite(b)):
        raise InputError(option, f"'{text}': both numbers must be finite")
    return a, b


@app.command("modal")
def modal_cmd(
    case: CaseArg,
    set_: SetOpt = None,
    output: OutOpt = None,
    as_json: JsonOpt = False,
    point: Annotated[Optional[list[str]], typer.Option("--point", metavar="X,Y", help="end-effector point X,Y [m]; repeatable (default: the pick point)")] = None,
    payload: Annotated[Optional[float], typer.Option("--payload", "--tool-mass", metavar="KG", help="lumped payload at the end effector [kg] (default: the case payload; --tool-mass: its old name)")] = None,
    load: Annotated[Optional[str], typer.Option("--load", metavar="FX,FY", help="static end-effector load FX,FY [N]: also print the deflection")] = None,
    grid: Annotated[Optional[int], typer.Option("--grid", min=2, max=1000, metavar="N", help="map the first three frequencies on an N x N workspace grid")] = None,
    along: Annotated[bool, typer.Option("--along", help="map the frequencies along the trajectory of the ik artefact")] = False,
    ik: Annotated[Optional[Path], typer.Option("--ik", metavar="FILE", help="with --along: use this ik artefact (checked against the case)")] = None,
    frequencies: Annotated[Optional[int], typer.Option("--frequencies", metavar="N", help="number of natural frequencies, lowest first (default 3; up to the model's elastic coordinates)")] = None,
) -> None:
    """Natural frequencies (and static deflection) of the elastic robot, eqs. 2.98-2.108."""
    with user_errors(case):
        if sum([bool(point), grid is not None, along]) > 1:
            raise InputError("--point/--grid/--along", "give at most one of --point, --grid and --along")
        if payload is not None and not 0 <= payload <= 1000:  # the range of the case's payload
            raise InputError("--payload", f"must be >= 0 kg and <= 1000 kg, got {payload:g}")
        if load is not None and (grid is not None or along):
            raise InputError("--load", "applies to --point only")
        if ik is not None and not along:
            raise InputError("--ik", "applies to --along only (the ik artefact whose trajectory is mapped)")
        points = [_pair(p, "--point") for p in point] if point else None
        F = _pair(load, "--load") if load else None
    options = dict(points=points, payload=payload, load=F, grid=grid, along=along)
    if frequencies is not None:
        options["n_modes"] = frequencies
    run_stage_cli("modal", case, set_, output, as_json, {"ik": ik}, **options)


@app.command("report")
def report_cmd(
    inputs: Annotated[list[Path], typer.Argument(metavar="ARTEFACTS...", help="artefact files or folders (searched for *.h5), or case files (their outputs/<name> folder)", show_default=False)],
    out: Annotated[Path, typer.Option("--out", metavar="DIR", help="folder for REPORT.md, tables/*.csv and figures/*.png")] = Path("outputs/report"),
    figures: Annotated[bool, typer.Option("--figures/--no-figures", help="draw the figures (matplotlib)")] = True,
    as_json: JsonOpt = False,
) -> None:
    """Thesis tables (ours / thesis / deviation, a verdict per table) and figures over artefacts."""
    from ..pipeline import output_dir
    from ..report.build import write_report
    from ..spec import load_case

    with user_errors():
        _guards.check_writable(out, kind="folder", option="--out")
        resolved = []
        for p in inputs:
            if p.suffix in (".yaml", ".yml"):
                resolved.append(output_dir(load_case(p), []))
            else:
                resolved.append(p)
        from ..report.index import skipped_note
        from .progress import ProgressBar

        note = skipped_note(resolved)  # a sweep's or a study's table among the artefacts
        if note:
            log(note)
        with ProgressBar("figures") as bar:
            summary = write_report(resolved, out, figures=figures, log=log, progress=bar)
    if as_json:
        sys.stdout.write(json.dumps(summary) + "\n")
    else:
        typer.echo(f"wrote {summary['report']}")
        for tid, status in summary["tables"].items():
            typer.echo(f"  Table {tid}: {status}")


@app.command("collect")
def collect_cmd(
    inputs: Annotated[list[Path], typer.Argument(metavar="ARTEFACTS...", help="artefact files or folders (searched for *.h5)", show_default=False)],
    csv_out: Annotated[Optional[Path], typer.Option("--csv", metavar="FILE", help="write the table here (default: stdout)")] = None,
    stage: Annotated[Optional[str], typer.Option("--stage", metavar="STAGE", help="keep only artefacts of this stage")] = None,
) -> None:
    """Gather the --json metrics of many runs into one CSV, one row per artefact."""
    from ..pipeline import STAGES
    from ..report.collect import collect_rows, to_csv
    from ..report.render import write_atomic

    with user_errors():
        if stage is not None and stage not in STAGES:
            raise InputError("--stage", f"unknown stage '{stage}'; allowed: {', '.join(STAGES)}")
        _guards.check_writable(csv_out, option="--csv")
        from ..report.index import skipped_note

        note = skipped_note(inputs)  # a sweep's or a study's table among the artefacts
        if note:
            log(note)
        columns, rows = collect_rows(inputs, stage)
        text = to_csv(columns, rows)
        if csv_out is None:
            sys.stdout.write(text)
        else:
            if csv_out.exists() and csv_out.suffix.lower() != ".csv":
                raise ArtifactError(f"{csv_out}: exists and is not a .csv file; refusing to overwrite it")
            write_atomic(csv_out, text)
            log(f"wrote {csv_out}: {len(rows)} rows")


@app.command("reproduce")
def reproduce_cmd(
    out: Annotated[Path, typer.Option("--out", metavar="DIR", help="folder for the artefacts and REPORT.md")] = Path("outputs/thesis"),
    cases_dir: Annotated[Path, typer.Option("--cases", metavar="DIR", help="folder of the thesis base cases")] = Path("cases/thesis"),
    figures: Annotated[bool, typer.Option("--figures/--no-figures", help="draw the figures (matplotlib)")] = True,
    studies: Annotated[bool, typer.Option("--studies", help="also run a small optimize study per set 1-3 (elastic_optimal, blend searched) and simulate its best design")] = False,
    elastic: Annotated[bool, typer.Option("--elastic/--no-elastic", help="run the section 'Time-optimal on the elastic robot' (12 runs of sets 1-3 under motor limits, elastic_optimal among them)")] = True,
    tracking: Annotated[bool, typer.Option("--tracking/--no-tracking", help="run the closed-loop section (36 track runs: sets 1-3, PD at three bandwidths, rigid and elastic feedforward, with and without a shaper)")] = True,
    shaping: Annotated[bool, typer.Option("--shaping/--no-shaping", help="run the chapter 'Beyond the thesis: vibration suppression' (63 shaped and unshaped runs and the sensitivity curves)")] = True,
    fecheck: Annotated[Optional[bool], typer.Option("--fecheck/--no-fecheck", help="replay sets 1-2 (poly7, 1/8 trapezoid) on the FE model for the section 'The model against finite elements' (12 FE replays; default: when Exudyn, adeptsim[fe], is installed)", show_default=False)] = None,
) -> None:
    """Run every case of chapters 2-4 and write OUT/REPORT.md (make thesis)."""
    import time

    from ..report.build import write_report
    from ..study.reproduce import execute_all, fecheck_runs, thesis_runs
    from .progress import ProgressBar

    t0 = time.monotonic()
    with user_errors():
        _guards.check_writable(out, kind="folder", option="--out")
        if fecheck is None:
            import importlib.util

            fecheck = importlib.util.find_spec("exudyn") is not None
            if not fecheck:
                log("reproduce: Exudyn is not installed, no FE check (pip install 'adeptsim[fe]')")
        runs = thesis_runs(shaping=shaping, tracking=tracking, elastic=elastic) + (fecheck_runs() if fecheck else [])
        root = out / "artefacts"
        with ProgressBar("reproduce", lines=True) as bar:
            execute_all(runs, cases_dir, root, progress=bar)
        if studies:
            from ..study.reproduce import elastic_studies, execute_study

            for st in elastic_studies():
                t1 = time.monotonic()
                log(f"study: {st.label}")
                execute_study(st, cases_dir, root, log=log)
                log(f"study {st.set} done in {time.monotonic() - t1:.1f} s")
        log(f"{len(runs)} runs done in {time.monotonic() - t0:.1f} s; writing the report")
        with ProgressBar("figures") as bar:
            summary = write_report([root], out, figures=figures, title="adeptsim: reproduction of the thesis",
                                   log=log, wall_time_s=time.monotonic() - t0, progress=bar)
    typer.echo(f"wrote {summary['report']}")
    for tid, status in summary["tables"].items():
        typer.echo(f"  Table {tid}: {status}")
    typer.echo(f"wall time: {time.monotonic() - t0:.1f} s")


@app.command("schema")
def schema_cmd() -> None:
    """Print the JSON schema of the case file."""
    from ..spec import schema_json

    sys.stdout.write(schema_json() + "\n")


@app.command("version")
def version_cmd() -> None:
    """Print the adeptsim version."""
    typer.echo(f"adeptsim {__version__}")


def command_for(argv: list[str]):
    """The click command of ``app`` for one command line, built lean.

    Typer builds the click command of every subcommand (evaluating all their option
    annotations) before it parses anything, about half the cost of ``adeptsim --help``.  Here
    only the subcommand named on the command line is built; for the top-level help (or an
    unknown name) the others are listed by name and the first paragraph of their docstring,
    which is what that help prints of them.  ``app`` itself stays complete (tests invoke it)."""
    import inspect

    from typer.core import TyperCommand
    from typer.main import get_command

    infos = {info.name: info for info in app.registered_commands}
    name = next((a for a in argv if not a.startswith("-")), None)
    full = app.registered_commands
    try:
        app.registered_commands = [infos[name]] if name in infos else []
        group = get_command(app)
    finally:
        app.registered_commands = full
    if name not in infos:
        for info in full:
            doc = inspect.getdoc(info.callback) or ""
            group.add_command(TyperCommand(info.name, help=doc, short_help=info.short_help, hidden=info.hidden))
    return group


def main() -> None:  # console-script entry point
    _guards.run_main(lambda: command_for(sys.argv[1:])())
from . import optimize_cmd  # noqa: E402,F401
from . import sweep_cmd  # noqa: E402,F401
from . import fecheck_cmd  # noqa: E402,F401
from . import plot_cmd  # noqa: E402,F401
from . import shape_cmd  # noqa: E402,F401
from . import control_cmd  # noqa: E402,F401
