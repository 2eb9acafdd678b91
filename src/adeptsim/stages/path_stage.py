"""Stage ``path``: the blended Adept cycle as an arc-length parameterisation (section 3.1)."""

from __future__ import annotations

import json

import numpy as np

from ..artifacts import Quantity, StageResult
from .registry import register
from ..spec import Case
from ..binding import path_from_params, path_params

GRID_STEP = 1.0e-4  # [m] arc-length spacing of the stored grid (exact evaluator used downstream)


@register("path", sections=("path",))
def run_path(case: Case, upstream: dict) -> StageResult:
    params = path_params(case.path)
    path = path_from_params(params)
    n = int(np.ceil(path.length / GRID_STEP)) + 1
    sigma = np.union1d(np.linspace(0.0, path.length, n), np.asarray(path.junctions, dtype=float))
    position, tangent, curvature = path.evaluate(sigma)
    return StageResult(
        datasets={
            "path/sigma": Quantity(sigma, "m", "arc length"),
            "path/position": Quantity(position, "m", "end-effector position (x, y) on the path"),
            "path/tangent": Quantity(tangent, "1", "unit tangent T"),
            "path/curvature": Quantity(curvature, "1/m", "signed curvature kappa (+ = left turn)"),
            "path/junctions": Quantity(np.asarray(path.junctions, dtype=float), "m",
                                       "arc length of every line/blend junction"),
        },
        summary={
            "total_length": Quantity(path.length, "m"),
            "blend_length": Quantity(path.blend_length, "m", "arc length of one corner blend"),
        },
        json={"total_length_m": float(path.length), "blend_length_m": float(path.blend_length)},
        # the exact evaluator's parameters: the stages downstream rebuild this path from them
        attrs={"path_params": params},
    )


def path_of(art):
    """The exact arc-length evaluator of the path that the ``path`` artefact ``art`` holds."""
    params = art.attrs["path_params"]
    return path_from_params(json.loads(params) if isinstance(params, str) else params)
