"""Helpers shared by the stages: build core objects from the validated case."""

from __future__ import annotations

from ..path import build_cycle
from ..profile import get_law
from ..spec import Case, PathSpec


def build_path(spec: PathSpec):
    """The exact arc-length evaluator of the Adept cycle described by ``spec``."""
    b = spec.blend
    return build_cycle(pick=tuple(spec.pick), lift=spec.lift, traverse=spec.traverse,
                       blend=b.type, d=b.d, e=b.e, degree=b.degree)


def build_law(case: Case):
    return get_law(case.profile.law, **case.profile.law_params)
