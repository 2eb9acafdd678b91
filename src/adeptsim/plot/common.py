"""What every thesis-figure function shares: reading its artefacts, writing its PNG, and the
``fig_x(artefacts, out, ...)`` / ``fig_x.draw(artefacts, ...)`` pair.

Each ``fig_*(artefacts, ..., out)`` writes a PNG (:data:`~.style.DPI` dots per inch) and
returns its path; ``fig_*.draw(artefacts, ...)`` (same arguments, no ``out``) returns the
:class:`~matplotlib.figure.Figure`.  Artefacts may be :class:`~adeptsim.artifacts.Artifact`
objects or paths to ``.h5`` files.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any, Callable, Sequence

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from ..artifacts import Artifact, read_artifact
from . import style as S

ArtLike = Any  # Artifact | str | Path


def load(a: ArtLike, stage: str) -> Artifact:
    if isinstance(a, Artifact):
        if a.stage != stage:
            raise ValueError(f"{a.path}: a '{a.stage}' artefact, expected a '{stage}' artefact")
        return a
    return read_artifact(Path(a), stage)


def load_all(arts, stage: str) -> list[Artifact]:
    if isinstance(arts, (Artifact, str, Path)):
        arts = [arts]
    out = [load(a, stage) for a in arts]
    if not out:
        raise ValueError(f"no '{stage}' artefact given")
    return out


def labels_for(arts: Sequence[Artifact], labels, **kw) -> list[str]:
    """``labels`` checked against ``arts``; ``None``: what differs among their cases
    (:func:`~.style.auto_labels`)."""
    if labels is None:
        return S.auto_labels([S.case_of(a) for a in arts], **kw)
    labels = list(labels)
    if len(labels) != len(arts):
        raise ValueError(f"{len(labels)} labels for {len(arts)} artefacts")
    return [str(s) for s in labels]


def save(fig: Figure, out) -> Path:
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with matplotlib.rc_context(S.RC):
        fig.savefig(out, dpi=S.DPI, metadata={"Software": None})
    return out


def public(draw: Callable[..., Figure], out_position: int):
    """Make ``fig_x(*args, out, **kw) -> Path`` from ``draw(*args, **kw) -> Figure``; ``out`` is
    positional argument number ``out_position`` (or the keyword ``out``)."""

    def decorator(stub: Callable) -> Callable:
        @functools.wraps(stub)
        def fig(*args, **kwargs):
            args = list(args)
            if "out" in kwargs:
                out = kwargs.pop("out")
            elif len(args) > out_position:
                out = args.pop(out_position)
            else:
                raise TypeError(f"{stub.__name__}() missing the output path 'out'")
            return save(draw(*args, **kwargs), out)

        fig.draw = draw  # type: ignore[attr-defined]
        return fig

    return decorator


def preset(fn: Callable, **kw) -> Callable:
    """``fn`` with keyword arguments preset (a figure id, a mode); still takes them explicitly."""

    @functools.wraps(fn)
    def wrapped(*args, **kwargs):
        return fn(*args, **{**kw, **kwargs})

    wrapped.draw = functools.partial(fn.draw, **{k: v for k, v in kw.items()})  # type: ignore[attr-defined]
    return wrapped


def cycle_polyline(case: dict) -> np.ndarray:
    """The unblended Adept cycle (pick, two corners, place) [m], shape (4, 2)."""
    p = case["path"]
    x0, y0 = (float(v) for v in p["pick"])
    h, Lt = float(p["lift"]), float(p["traverse"])
    return np.array([[x0, y0], [x0, y0 - h], [x0 + Lt, y0 - h], [x0 + Lt, y0]])
