"""``adeptsim optimize CASE``: design the trajectory with Optuna (``adeptsim.study.optimize``)."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from . import app, log, user_errors
from . import CaseArg, JsonOpt, SetOpt


def _drawer(figures: bool):
    """The figures of a study (matplotlib imported only when they are drawn)."""
    if not figures:
        return None
    from ..plot.optimize_figures import draw_all

    return draw_all


@app.command("optimize")
def optimize_cmd(
    case: CaseArg,
    set_: SetOpt = None,
    as_json: JsonOpt = False,
    out: Annotated[Optional[Path], typer.Option("--out", metavar="DIR", help="folder for optimize.h5, pareto.csv, best.yaml, figures/ [default: outputs/<case>]")] = None,
    storage: Annotated[Optional[str], typer.Option("--storage", metavar="URL", help="Optuna storage (SQLAlchemy URL) [default: sqlite:///<out>/study.db]")] = None,
    study: Annotated[Optional[str], typer.Option("--study", metavar="NAME", help="study name in the storage [default: the case name]")] = None,
    jobs: Annotated[int, typer.Option("--jobs", min=1, max=64, metavar="N", help="processes sharing the study (Optuna's parallelism)")] = 1,
    figures: Annotated[bool, typer.Option("--figures/--no-figures", help="draw the figures and simulate the thesis's twelve trajectories for them")] = True,
    workers: Annotated[Optional[int], typer.Option("--workers", metavar="N", min=1, max=512, help="evaluate the trials on a local Dask cluster of N worker processes")] = None,
    scheduler: Annotated[Optional[str], typer.Option("--scheduler", metavar="ADDRESS", help="evaluate the trials on an existing Dask cluster (tcp://HOST:PORT)")] = None,
    timeout: Annotated[float, typer.Option("--timeout", metavar="SECONDS", min=0.1, help="with --scheduler: give up connecting after this long")] = 10.0,
) -> None:
    """Find the trajectory that minimises the case's optimize.objectives under its constraints
    (a durable Optuna study: Ctrl-C and run again to resume)."""
    _optimize(case, set_, as_json, out, storage, study, jobs, figures, workers, scheduler, timeout)


def _optimize(case, set_, as_json, out, storage, study, jobs, figures, workers, scheduler, timeout) -> None:
    import time

    from ..pipeline import output_dir
    from ..spec import load_case
    from ..study.optimize_run import run
    from .progress import ProgressBar

    sets = set_ or []
    t0 = time.monotonic()
    with user_errors(case):
        c = load_case(case, sets)
        if c.optimize is None:
            from ..errors import InputError

            raise InputError("optimize", "this case has no optimize section; see `adeptsim schema` (optimize.space, "
                                         "objectives, constraints, trials)")
        out_dir = Path(out) if out is not None else _default_out(case, sets, output_dir, load_case)
        from .guards import check_writable  # before any computation: a folder that cannot be written
        check_writable(out_dir, kind="folder", option="--out" if out is not None else "output folder")
        with ProgressBar("optimize") as bar:
            def progress(done: int, total: int, best: float | None) -> None:
                shown = "-" if best is None else f"{best:.5g}"
                bar.label = f"optimize {done}/{total} best {c.optimize.objectives[0]} {shown}"
                bar(done / total)
            try:
                summary = run(c, out_dir, storage_url=storage, study_name=study, jobs=jobs,
                              figures=figures, progress=progress, log=log, workers=workers,
                              scheduler=scheduler, connect_timeout=timeout, draw=_drawer(figures))
            except KeyboardInterrupt:
                bar.close()
                typer.echo("adeptsim: interrupted; the finished trials are kept in the study "
                           "(run the same command to resume)", err=True)
                raise typer.Exit(130)
    if as_json:
        sys.stdout.write(json.dumps(summary) + "\n")
        return
    _print_summary(summary, out_dir, time.monotonic() - t0)


#: Overrides that continue a study rather than define another one (the folder stays).
_RUN_KEYS = ("optimize.trials", "optimize.seed", "optimize.sampler")


def _default_out(case_file: Path, sets: list[str], output_dir, load_case) -> Path:
    """``outputs/<name>`` (or the folder of the case as overridden), ignoring ``--set`` of the
    trial count, seed or sampler: ``--set optimize.trials=500`` extends the same study."""
    kept = [s for s in sets if s.split("=", 1)[0].strip() not in _RUN_KEYS]
    return output_dir(load_case(case_file, kept), kept, base=load_case(case_file) if kept else None)


def _print_summary(s: dict, out_dir: Path, wall: float) -> None:
    typer.echo(f"study '{s['study']}' in {s['storage']}: {s['n_trials']} trials "
               f"({s['n_complete']} simulated, {s['n_pruned']} pruned), {s['n_feasible']} feasible, {wall:.1f} s")
    b = s.get("best")
    if b is None:
        typer.echo("no feasible design yet: relax optimize.constraints, widen the space or add trials")
    else:
        objs = ", ".join(f"{k} {v:.6g}" for k, v in b["objectives"].items())
        typer.echo(f"best: trial {b['trial']}: {objs}")
        for k, v in b["params"].items():
            typer.echo(f"  {k} = {v}")
        m = b["metrics"]
        typer.echo(f"  t_f {m['cycle_time']:.4g} s, settling {m['settling_time']:.4g} s, peak torque "
                   f"{m['max_torque']:.4g} N m, residual {m['residual_vibration'] * 1e6:.3g} um"
                   if m.get("settling_time") is not None else
                   f"  t_f {m['cycle_time']:.4g} s, not settled, peak torque {m['max_torque']:.4g} N m")
        typer.echo(f"  reproduce: adeptsim simulate {out_dir / 'best.yaml'} --json")
    st = s.get("start")
    if st is not None:
        what = (", ".join(f"{k} {v:.6g}" for k, v in st["objectives"].items()) if st["state"] == "COMPLETE"
                else f"pruned: {st['reason']}")
        typer.echo(f"start: trial {st['trial']} (elastic_optimal on the case's path): {what}"
                   + ("" if st["feasible"] or st["state"] != "COMPLETE" else " (infeasible)"))
    typer.echo(f"Pareto front: {len(s['pareto'])} designs -> {out_dir / 'pareto.csv'}")
    refs = s.get("references")
    if refs:
        n = sum(r["dominated"] for r in refs)
        typer.echo(f"thesis trajectories dominated by the front: {n} of {len(refs)}")
    typer.echo(f"wrote {out_dir / 'optimize.h5'}")
