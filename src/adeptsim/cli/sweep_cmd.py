"""``adeptsim sweep SWEEP.yaml``: a design-space study on a Dask cluster.

Thin layer: reads the options, expands and checks the sweep file, runs it through
:func:`adeptsim.study.sweep.run_sweep` (which imports Dask) and maps the outcome to an exit
code: 0 every case ok, 1 some cases failed (the count is printed), 2 bad input, 130 Ctrl-C.
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path
from typing import Annotated, Optional

import typer

from . import app, log, user_errors


class SweepProgress:
    """``sweep [#####-----] 120/200 done, 3 failed, 1.9 cases/s, eta 42 s`` on stderr (a terminal
    or ``ADEPTSIM_PROGRESS=1``), redrawn at most every 0.2 s."""

    def __init__(self, label: str, min_interval: float = 0.2, width: int = 24):
        self.label, self.min_interval, self.width = label, min_interval, width
        self.enabled = sys.stderr.isatty() or os.environ.get("ADEPTSIM_PROGRESS") == "1"
        self._last = 0.0
        self._drawn = False

    def __call__(self, s, rate: float) -> None:
        now = time.monotonic()
        if not self.enabled or (s.done < s.total and now - self._last < self.min_interval):
            return
        self._last = now
        f = s.done / max(s.total, 1)
        n = int(round(f * self.width))
        left = s.total - s.done
        eta = f", eta {left / rate:.0f} s" if rate > 0 and left else ""
        sys.stderr.write(f"\r{self.label} [{'#' * n}{'-' * (self.width - n)}] {s.done}/{s.total} done, "
                         f"{s.failed} failed, {rate:.2f} cases/s{eta}   ")
        sys.stderr.flush()
        self._drawn = True

    def close(self) -> None:
        if self._drawn:
            sys.stderr.write("\n")
            sys.stderr.flush()
            self._drawn = False


@app.command("sweep")
def sweep_cmd(
    sweep_file: Annotated[Path, typer.Argument(metavar="SWEEP.yaml", help="sweep file (YAML): base or case, stage, grid/zip/random/overrides_csv", show_default=False)],
    workers: Annotated[Optional[int], typer.Option("--workers", metavar="N", min=1, max=512, help="worker processes of the local Dask cluster [default: the cores]")] = None,
    scheduler: Annotated[Optional[str], typer.Option("--scheduler", metavar="ADDRESS", help="address of an existing Dask scheduler (tcp://HOST:PORT) instead of a local cluster")] = None,
    out: Annotated[Optional[Path], typer.Option("--out", metavar="DIR", help="folder of sweep.csv and sweep.h5 [default: outputs/<sweep file name>]")] = None,
    timeout: Annotated[float, typer.Option("--timeout", metavar="SECONDS", min=0.1, help="with --scheduler: give up connecting after this long")] = 10.0,
    resume: Annotated[bool, typer.Option("--resume/--no-resume", help="skip the cases of an earlier run whose artefacts are fresh")] = True,
    plot: Annotated[Optional[tuple[str, str, str]], typer.Option("--plot", metavar="KEY_X KEY_Y METRIC", help="draw METRIC over two swept keys (heat map) and against KEY_X per law (lines)")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print one JSON object with the sweep's summary on stdout")] = False,
) -> None:
    """Evaluate every case of a sweep on a Dask cluster; one table (sweep.csv, sweep.h5) of keys and metrics."""
    _sweep(sweep_file, workers, scheduler, out, timeout, resume, plot, as_json)


def _sweep(sweep_file, workers, scheduler, out, timeout, resume, plot, as_json) -> None:
    from ..study.sweep import read_sweep

    with user_errors(sweep_file):
        sweep = read_sweep(sweep_file)
        if workers is not None and scheduler:
            from ..errors import InputError

            raise InputError("--workers", "applies to the local cluster; the workers of --scheduler are its own")
        if plot:
            from ..plot.sweep_figures import check_plot_keys

            check_plot_keys(sweep.key_names, plot[0], plot[1])
    out_dir = out if out is not None else Path("outputs") / sweep.name

    from ..study.sweep import run_sweep

    bar = SweepProgress(f"sweep {sweep.name}")
    with user_errors(sweep_file):
        try:
            summary = run_sweep(sweep, out_dir, workers=workers, scheduler=scheduler, resume=resume,
                                connect_timeout=timeout,
                                progress=bar, log=log)
        finally:
            bar.close()
    if summary.interrupted:
        log(f"sweep stopped after {summary.done} of {summary.total} cases ({summary.table} holds them, "
            "no partial artefact); run the same command again to finish")
        raise typer.Exit(130)
    figures: list[str] = []
    if plot:
        from ..plot.sweep_figures import draw_sweep_figures

        with user_errors(sweep_file):
            figures = [str(p) for p in draw_sweep_figures(summary.h5, *plot, out_dir / "figures")]
    for msg in summary.failures[:5]:
        log(f"failed: {msg}")
    ok = summary.done - summary.failed
    plural = "s" if summary.workers != 1 else ""
    where = f"on {summary.workers} worker{plural}" if summary.workers else "(nothing left to run)"
    line = (f"{summary.total} cases: {ok} ok, {summary.failed} failed, {summary.skipped} reused from an "
            f"earlier run; {summary.wall_time_s:.1f} s {where}")
    if as_json:
        sys.stdout.write(json.dumps({
            "cases": summary.total, "ok": ok, "failed": summary.failed, "reused": summary.skipped,
            "table_csv": str(summary.table), "table_h5": str(summary.h5), "figures": figures,
            "wall_time_s": summary.wall_time_s, "workers": summary.workers}) + "\n")
    else:
        typer.echo(f"wrote {summary.table} and {summary.h5}")
        for f in figures:
            typer.echo(f"wrote {f}")
        typer.echo(line)
    if as_json:
        log(line)
    if summary.failed:
        raise typer.Exit(1)
