"""``adeptsim shape CASE``: sensitivity of input shapers to frequency error.

Thin layer over :mod:`adeptsim.stages.shape_stage`: each ``--shaper`` is designed on the
case's robot and simulated (full elastic model) on robots whose frequencies are ``r`` times
the design values (Young's modulus x r^2) for every ``--ratio``; the result is, per shaper,
the shaped residual vibration at each ``r`` over that of the unshaped base law at ``r = 1``,
and per mode the shaped over the unshaped amplitude at the same ``r`` (artefact shape.h5).
"""

from __future__ import annotations

from typing import Annotated, Optional

import typer

from . import CaseArg, JsonOpt, OutOpt, SetOpt, app, run_stage_cli, user_errors


def _ratios(text: str | None):
    if text is None:
        return None
    from ..errors import InputError

    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        with user_errors():
            raise InputError("--ratios", f"{text!r} is not a comma-separated list of numbers such as 0.8,1,1.2") from None


@app.command("shape")
def shape_cmd(
    case: CaseArg,
    set_: SetOpt = None,
    output: OutOpt = None,
    as_json: JsonOpt = False,
    shaper: Annotated[Optional[list[str]], typer.Option("--shaper", metavar="NAME", help="shaper to assess (zv, zvd, mzv, ei, 2hump_ei); repeatable [default: zv, zvd, ei]")] = None,
    ratios: Annotated[Optional[str], typer.Option("--ratios", metavar="R1,R2,..", help="frequency ratios f/f_design [default: 0.7,0.8,...,1.3]")] = None,
    mode: Annotated[Optional[list[int]], typer.Option("--mode", metavar="K", help="mode to shape, 1 = lowest; repeatable [default: 1 and 2]")] = None,
    space: Annotated[str, typer.Option("--space", help="shape the path coordinate (path) or the task-space position (task)")] = "task",
) -> None:
    """Sensitivity curves of input shapers: residual vibration vs frequency error, elastic model."""
    from .progress import ProgressBar

    with ProgressBar("shape") as bar:
        run_stage_cli("shape", case, set_, output, as_json, shapers=shaper, ratios=_ratios(ratios), modes=mode or None,
                      space=space, progress=bar)
