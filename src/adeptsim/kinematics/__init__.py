"""Rigid geometric and kinematic model of the planar five-bar (section 2.2 of the thesis).

Modules by subject: :mod:`~adeptsim.kinematics.geometry` (the inverse and direct geometric
models, eqs. 2.58-2.65, and the working mode), :mod:`~adeptsim.kinematics.rates` (joint rates
and accelerations from the end-effector motion, eqs. 2.80-2.85) and
:mod:`~adeptsim.kinematics.reach` (singularity measures, reach checks and workspace maps,
section 2.3.2).  This package exports their public API.

Conventions (fixed for the whole package)
-----------------------------------------
* End-effector points ``X`` are ``(n, 2)`` arrays ``[x, y]`` [m]; a single point may be
  given as ``(2,)`` and then every result loses its leading axis as well.
* Joint coordinates are ``(n, 4)`` arrays ``q = [q11, q12, q21, q22]`` [rad]: absolute angles,
  measured from +x, of the proximal-left, distal-left, proximal-right and distal-right links
  (eqs. 2.58/2.59)::

      X = (-a, 0) + l1 (cos q11, sin q11) + l2 (cos q12, sin q12)      (left leg,  i = 1)
      X = (+a, 0) + l1 (cos q21, sin q21) + l2 (cos q22, sin q22)      (right leg, i = 2)

  The actuated coordinates are ``q_a = q[:, [0, 2]]``.
* Time runs along axis 0.  Along a trajectory the angles are unwrapped (``np.unwrap`` along
  axis 0), so they are continuous in time and may leave (-pi, pi]; the first sample is always
  the principal value in (-pi, pi].

Printed-equation errata handled here (see the docstrings): eq. 2.60 (missing ``y``,
:mod:`~adeptsim.kinematics.geometry`), eq. 2.64 (``y - (-l1 sin q11)`` must read
``y - l1 sin q11``), eq. 2.85 (``qdot_L2`` must read ``qdot_Li``).
"""

from adeptsim.kinematics.geometry import dgm, igm
from adeptsim.kinematics.rates import joint_accels, joint_motion, joint_rates, joint_trajectory
from adeptsim.kinematics.reach import DEFAULT_MARGIN, check_reachable, singularity_measures, workspace_map

__all__ = [
    "igm",
    "dgm",
    "joint_rates",
    "joint_accels",
    "joint_motion",
    "joint_trajectory",
    "singularity_measures",
    "check_reachable",
    "workspace_map",
    "DEFAULT_MARGIN",
]
