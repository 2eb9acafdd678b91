"""The case specification: what a user writes, validated before any stage runs.

* :mod:`~adeptsim.spec.case`: the case schema (pydantic): :class:`Case` and its renamed keys;
  its sections in :mod:`~adeptsim.spec.sections` and :mod:`~adeptsim.spec.control`, the rules
  they share in :mod:`~adeptsim.spec.base`;
* :mod:`~adeptsim.spec.loading`: reading a case file, the ``--set`` overrides and the one-line
  messages that name the file and the field;
* :mod:`~adeptsim.spec.optimize`, :mod:`~adeptsim.spec.space`: the ``optimize`` section and
  its search space, checked against the case schema;
* :mod:`~adeptsim.spec.sweep`: the sweep file of ``adeptsim sweep``.

The names below are the package's interface (``from adeptsim.spec import Case, load_case``).
"""

from .base import MAX_LENGTH, MAX_SAMPLES, MIN_SAMPLES
from .case import RENAMED_KEYS, Case, schema_json
from .control import ControlSpec
from .sections import (BlendSpec, IkSpec, LinkSpec, MotorSpec, PathSpec, ProfileSpec, RobotSpec, SamplingSpec,
                       ShaperSpec, SimulationSpec)
from .loading import (DuplicateKeyError, apply_overrides, describe_source, load_case, override_tag, overrides_behind,
                      parse_override)
from .optimize import OptimizeSpec

__all__ = ["Case", "LinkSpec", "MotorSpec", "RobotSpec", "BlendSpec", "PathSpec", "ShaperSpec", "ProfileSpec",
           "SamplingSpec", "IkSpec", "SimulationSpec", "ControlSpec", "OptimizeSpec", "RENAMED_KEYS", "MAX_LENGTH", "MIN_SAMPLES", "MAX_SAMPLES",
           "schema_json", "load_case", "apply_overrides", "describe_source", "override_tag", "overrides_behind",
           "parse_override", "DuplicateKeyError"]
