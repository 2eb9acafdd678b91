"""Motion laws and input shapers (section 3.2 of the thesis, and input shaping beyond it).

One module per law (:mod:`.poly7`, :mod:`.trapezoid`, :mod:`.bangbang`, :mod:`.jerk_limited`
with Ruckig, :mod:`.time_optimal` with TOPP-RA, :mod:`.elastic_optimal` with CasADi) and the input shapers (:mod:`.shapers`, applied
by :mod:`.shaped`); :mod:`.registry` holds the name -> class maps the case schema reads.
Ruckig, TOPP-RA and CasADi are imported only when their law is built.
"""

from .registry import LAWS, SHAPERS, law_names, register_law, register_shaper, shaper_names
from .base import Law, MotionLaw, get_law, numeric_peak_rate
from .poly7 import Poly7
from .trapezoid import Trapezoid
from .bangbang import BangBang
from .jerk_limited import JerkLimited
from .time_optimal import TimeOptimal
from .elastic_optimal import ElasticOptimal
from .shapers import EI, MZV, ZV, ZVD, Shaper, TwoHumpEI, get_shaper, sensitivity
from .shaped import ShapedLaw, shape_law
from .context import LawContext, Motors

__all__ = [
    "LAWS", "SHAPERS", "law_names", "shaper_names", "register_law", "register_shaper",
    "Law", "MotionLaw", "get_law", "numeric_peak_rate", "Poly7", "Trapezoid", "BangBang",
    "JerkLimited", "TimeOptimal", "ElasticOptimal", "Shaper", "ZV", "ZVD", "MZV", "EI", "TwoHumpEI", "get_shaper",
    "sensitivity", "ShapedLaw", "shape_law", "LawContext", "Motors",
]
