"""``adeptsim track CASE`` (the closed-loop run of the cycle) and ``adeptsim loop CASE`` (the
linear analysis of the sampled joint loop at poses): the commands of the case's ``control``
section (docs/control.md)."""

from __future__ import annotations

from typing import Annotated, Optional

import typer

from . import CaseArg, JsonOpt, OutOpt, SetOpt, _pair, app, run_stage_cli, user_errors
from ..errors import InputError


@app.command("track")
def track_cmd(case: CaseArg, set_: SetOpt = None, output: OutOpt = None, as_json: JsonOpt = False) -> None:
    """Closed-loop run of the cycle under the case's joint controller (control section): tracking error, torques, vibration."""
    from .progress import ProgressBar

    with ProgressBar("track") as bar:
        run_stage_cli("track", case, set_, output, as_json, progress=bar)


@app.command("loop")
def loop_cmd(
    case: CaseArg,
    set_: SetOpt = None,
    output: OutOpt = None,
    as_json: JsonOpt = False,
    point: Annotated[Optional[list[str]], typer.Option("--point", metavar="X,Y", help="end-effector point X,Y [m]; repeatable (default: the pick point)")] = None,
    along: Annotated[Optional[int], typer.Option("--along", metavar="N", help="N poses evenly spaced in time along the trajectory of the ik artefact")] = None,
) -> None:
    """Linear analysis of the sampled joint loop at poses: margins per motor, closed-loop poles, step response."""
    with user_errors(case):
        if point and along is not None:
            raise InputError("--point/--along", "give at most one of --point and --along")
        points = [_pair(p, "--point") for p in point] if point else None
    run_stage_cli("loop", case, set_, output, as_json, points=points, along=along)
