"""``adeptsim fecheck CASE``: the assumed-modes model against an Exudyn FE model.

Thin layer over :mod:`adeptsim.stages.fecheck_stage`: ``--point X,Y`` (repeatable) compares the
locked-motor frequencies; without it the case's ``simulate`` artefact (run first when missing
or stale) is replayed in the FE model.  Without the optional extra it prints how to install
it and exits 2.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from . import CaseArg, JsonOpt, OutOpt, SetOpt, app, fail, log, run_stage_cli, user_errors


def frequency_table(result: dict) -> str:
    """The ``--point`` result as aligned text: mode, FE and AMM frequency and label, AMM/FE - 1."""
    lines = [f"FE: {result['n_elements']} ANCF elements per link; AMM: {result['distal_bending_modes']} distal "
             f"bending modes; tool mass {result['payload_kg']:g} kg"]
    for row in result["points"]:
        x, y = row["point"]
        lines.append(f"point ({x:g}, {y:g}) m")
        lines.append(f"  {'mode':>4}  {'FE [Hz]':>10}  {'FE mode':<17} {'AMM [Hz]':>10}  {'AMM mode':<17} {'AMM/FE-1':>9}")
        for k, (ff, lf) in enumerate(zip(row["fe_frequencies_hz"], row["fe_modes"])):
            if k < len(row["amm_frequencies_hz"]):
                fa, la = row["amm_frequencies_hz"][k], row["amm_modes"][k]
                lines.append(f"  {k + 1:>4}  {ff:>10.2f}  {lf:<17} {fa:>10.2f}  {la:<17} {100 * (fa / ff - 1):>+8.2f}%")
            else:
                lines.append(f"  {k + 1:>4}  {ff:>10.2f}  {lf:<17}")
    return "\n".join(lines)


@app.command("fecheck")
def fecheck_cmd(
    case: CaseArg,
    set_: SetOpt = None,
    output: OutOpt = None,
    as_json: JsonOpt = False,
    point: Annotated[Optional[list[str]], typer.Option("--point", metavar="X,Y", help="end-effector point X,Y [m]: FE and AMM frequencies there; repeatable (default: replay the simulate artefact)")] = None,
    elements: Annotated[int, typer.Option("--elements", min=1, max=64, metavar="N", help="ANCF elements per link")] = 8,
    dt: Annotated[Optional[float], typer.Option("--dt", metavar="S", help="FE time step [s] for the replay (default: the simulate artefact's)")] = None,
    payload: Annotated[Optional[float], typer.Option("--payload", "--tool-mass", metavar="KG", help="with --point: lumped payload [kg] (default: the case payload; --tool-mass: its old name)")] = None,
    simulate: Annotated[Optional[Path], typer.Option("--simulate", metavar="FILE", help="replay this simulate artefact (checked against the case)")] = None,
    nonlinear: Annotated[bool, typer.Option("--nonlinear", help="replay: compare with the nonlinear AMM (simulate --nonlinear) instead of the default linearised one")] = False,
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
        if point and nonlinear:
            raise InputError("--nonlinear", "applies to the replay (without --point)")
        if payload is not None and not point:
            raise InputError("--payload", "applies with --point only (the replay uses the case payload)")
        if dt is not None and not dt > 0:
            raise InputError("--dt", f"must be > 0 s, got {dt:g}")
        points = [_pair(p, "--point") for p in point] if point else None
    if points is not None:
        if as_json:
            run_stage_cli("fecheck", case, set_, output, as_json, points=points, n_elements=elements,
                          payload=payload)
            return
        from ..store import run_for_cli

        with user_errors(case):
            art = run_for_cli("fecheck", case, set_ or [], output, None, log=log, points=points,
                              n_elements=elements, payload=payload)
        typer.echo(f"wrote {art.path}")
        typer.echo(frequency_table(art.json))
        return
    from .progress import ProgressBar

    with ProgressBar("fecheck") as bar:
        opts = {"nonlinear": True} if nonlinear else {}
        run_stage_cli("fecheck", case, set_, output, as_json, {"simulate": simulate}, n_elements=elements,
                      dt=dt, replay=True, progress=bar, **opts)
