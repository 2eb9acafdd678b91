"""``adeptsim plot ARTEFACT [-o FILE.png]``: draw what one stage run computed.

The figure depends on the artefact's stage (:mod:`adeptsim.plot.artifact_figures`): the
blended cycle (path), s, X', X'' against t (profile), joint angles, rates and accelerations
(ik), the conditioning maps (workspace), frequency maps, frequencies along the cycle or the
point table as bars (modal), torques, end-effector error, elastic coordinates and their
spectrum with t_f and the hold marked (simulate), shaper sensitivity curves (shape), FE
against AMM frequencies or the replayed torques and error (fecheck).  matplotlib is imported
only here.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from . import app, guards, user_errors
from ..errors import ArtifactError, InputError

_PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _is_png(path: Path) -> bool:
    try:
        with open(path, "rb") as f:
            return f.read(8) == _PNG_MAGIC
    except OSError:
        return False


def _default_png(artefact: Path, art) -> Path:
    """``ARTEFACT`` with ``.png``; for an artefact inside the store (``outputs/.store/``), which
    holds artefacts only, ``<stage>-<identity>.png`` in the current folder."""
    from ..pipeline import in_store

    if in_store(artefact):
        return Path(f"{art.stage}-{art.identity[:12]}.png")
    return artefact.with_suffix(".png")


@app.command("plot")
def plot_cmd(
    artefact: Annotated[Path, typer.Argument(metavar="ARTEFACT", help="an artefact (.h5) of any stage",
                                             show_default=False)],
    output: Annotated[Optional[Path], typer.Option("-o", "--output", metavar="FILE.png",
                                                   help="figure to write [default: ARTEFACT with .png]")] = None,
) -> None:
    """Draw one artefact (what a stage computed) to a PNG figure."""
    with user_errors():
        from ..artifacts import read_artifact

        art = read_artifact(artefact)
        out = Path(output) if output is not None else _default_png(artefact, art)
        if out.suffix.lower() != ".png":
            raise InputError("-o", f"'{out}': the figure is a PNG; give a file name ending in .png")
        guards.check_writable(out, option="-o" if output is not None else "")
        if out.exists() and not _is_png(out):
            raise ArtifactError(f"{out}: exists and is not a PNG image; refusing to overwrite it")
        from ..plot.artifact_figures import plot_artifact

        try:
            plot_artifact(art, out)
        except KeyError as exc:
            raise ArtifactError(f"{artefact}: lacks the dataset {exc} that its '{art.stage}' figure draws "
                                f"(an artefact of another adeptsim version? re-run the stage)") from None
    typer.echo(f"wrote {out}")
