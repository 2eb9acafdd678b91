"""Plain, immutable description of the five-bar robot used by the numerical core.

The pydantic case model (:mod:`adeptsim.spec`) converts to this; the core never sees YAML.
Defaults are those of Table 2.2 of the thesis, and this module is their one place: the case
schema (:class:`adeptsim.spec.RobotSpec`, :class:`adeptsim.spec.LinkSpec`) reads its defaults
from these dataclasses (``tests/test_spec_properties.py`` checks that they agree).
"""

from __future__ import annotations

from dataclasses import dataclass
import math


@dataclass(frozen=True)
class Link:
    """A uniform circular link.  length [m], diameter [m], number of assumed modes.

    ``n_bending_modes``: pinned-pinned bending modes of a distal link (beyond the thesis,
    ``docs/distal_bending.md``); 0, the thesis's rigid-in-bending distal link, by default.
    """

    length: float
    diameter: float
    n_modes: int = 3
    n_bending_modes: int = 0

    @property
    def area(self) -> float:
        """Cross-section area A = pi D^2 / 4 [m^2] (eq. 2.57)."""
        return math.pi * self.diameter**2 / 4.0

    @property
    def second_moment(self) -> float:
        """Second moment of area I = pi D^4 / 64 [m^4] (eq. 2.55)."""
        return math.pi * self.diameter**4 / 64.0


@dataclass(frozen=True)
class Robot:
    """The planar five-bar: two proximal (bending) and two distal (axial) links.

    base_offset: a [m], the actuated joints sit at (-a, 0) (left) and (+a, 0) (right).
    working_mode: eps for the left and right leg in eqs. 2.61/2.63.
    """

    base_offset: float = 0.1
    proximal: Link = Link(0.24, 0.035, 3)
    distal: Link = Link(0.38079, 0.035, 3)
    density: float = 2710.0
    youngs_modulus: float = 70.0e9
    working_mode: tuple[int, int] = (1, -1)

    def link_mass(self, link: Link) -> float:
        """Mass of a link rho A l [kg] (Table 2.2: 0.6258 and 0.9928 kg)."""
        return self.density * link.area * link.length
