"""Geometric paths of section 3.1: corner blends and the blended Adept cycle.

``build_cycle(...)`` returns a :class:`CyclePath`, evaluated exactly at arc length;
:data:`BLENDS` maps the YAML name (``path.blend.type``) to the blend class.
"""

from .base import BLENDS, Blend, MirroredBlend, PhiBlend, SharpCorner, register_blend
from .clothoid import ClothoidBlend
from .lame import LameBlend
from .polar import PolarBlend
from .cycle import CyclePath, build_cycle

__all__ = [
    "BLENDS",
    "Blend",
    "PhiBlend",
    "MirroredBlend",
    "SharpCorner",
    "LameBlend",
    "ClothoidBlend",
    "PolarBlend",
    "CyclePath",
    "build_cycle",
    "register_blend",
]
