"""``adeptsim fecheck CASE``: the assumed-modes model against an Exudyn FE model (issue 14).

Thin layer over :mod:`adeptsim.stages.fecheck_stage`: ``--point X,Y`` (repeatable) compares the
locked-motor frequencies; without it the case's ``simulate`` artefact (run first when missing
or stale) is replayed in the FE model.  Without the optional extra it prints how to install
it and exits 2.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from . import CaseArg, JsonOpt, OutOpt, SetOpt, app, fail, run_stage_cli, user_errors


@app.command("fecheck")
def fecheck_cmd(
    case: CaseArg,
    set_: SetOpt = None,
    output: OutOpt = None,
    as_json: JsonOpt = False,
    point: Annotated[Optional[list[str]], typer.Option("--point", metavar="X,Y", help="end-effector point X,Y [m]: FE and AMM frequencies there; repeatable (default: replay the simulate artefact)")] = None,
    elements: Annotated[int, typer.Option("--elements", min=1, max=64, metavar="N", help="ANCF elements per link")] = 8,
    dt: Annotated[Optional[float], typer.Option("--dt", metavar="S", help="FE time step [s] for the replay (default: the simulate artefact's)")] = None,
    tool_mass: Annotated[Optional[float], typer.Option("--tool-mass", metavar="KG", help="with --point: lumped tool mass [kg] (default: the case payload)")] = None,
    simulate: Annotated[Optional[Path], typer.Option("--simulate", metavar="FILE", help="replay this simulate artefact (checked against the case)")] = None,
) -> None:
    """Cross-check against finite elements: frequencies at points, or the cycle replayed (torques, vibration)."""
    from ..cli import _pair
    from ..errors import InputError
    from ..fe import INSTALL_HINT

    try:
        import exudyn  # noqa: F401
    except ImportError:
        fail(INSTALL_HINT)
    with user_errors(case):
        if point and dt is not None:
            raise InputError("--dt", "applies to the replay (without --point)")
        if tool_mass is not None and not point:
            raise InputError("--tool-mass", "applies with --point only (the replay uses the case payload)")
        if dt is not None and not dt > 0:
            raise InputError("--dt", f"must be > 0 s, got {dt:g}")
        points = [_pair(p, "--point") for p in point] if point else None
    if points is not None:
        run_stage_cli("fecheck", case, set_, output, as_json, points=points, n_elements=elements, tool_mass=tool_mass)
        return
    from .progress import ProgressBar

    with ProgressBar("fecheck") as bar:
        run_stage_cli("fecheck", case, set_, output, as_json, {"simulate": simulate}, n_elements=elements,
                      dt=dt, replay=True, progress=bar)
