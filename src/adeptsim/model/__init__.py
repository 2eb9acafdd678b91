"""Elastic assumed-modes model of the five-bar (chapter 2 of the thesis).

Layers, each a set of plain functions of configuration (no hidden state):

* :mod:`~adeptsim.model.shape_functions`: shape functions (eqs. 2.4, 2.5, Table 2.1; pinned-pinned
  bending of the distal links, ``docs/distal_bending.md``);
* :mod:`~adeptsim.model.links`: one link's mass matrix ``M_j(q_e)``, its gradient and its
  stiffness, integrated from the shape functions (eqs. 2.9-2.19);
* :mod:`~adeptsim.model.mechanism`: the mechanism in the coordinates ``q = (q_a, q_e, q_p)``
  of eq. 2.36 (documented there): its link models, loop closure and the Jacobians A, B, C,
  J_a, J_e (2.86-2.96);
* :mod:`~adeptsim.model.assembly`: the terms assembled from the links: inertia matrix
  (2.20-2.25), stiffness, gravity forces (2.30-2.33), ``M_freq`` (2.104);
* :mod:`~adeptsim.model.modal`: natural frequencies, mode shapes and static deflections
  (2.98-2.108), batched over end-effector points.
"""

from adeptsim.model.assembly import (
    frequency_mass_matrix,
    gravity_forces,
    inertia_gradient,
    inertia_matrix,
    stiffness_matrix,
)
from adeptsim.model.links import LinkModel, distal_model, link_model, proximal_model
from adeptsim.model.mechanism import (
    LINK_NAMES,
    N_A,
    N_P,
    PASSIVE_NAMES,
    Mechanism,
    closure_jacobians,
    closure_residual,
    dependent_jacobians,
    build_mechanism,
    parallel_measure,
    rigid_configuration,
    solve_passive,
)
from adeptsim.model.modal import ModalResult, frequencies, modal_matrices, mode_shapes, reachable, static_deflection
from adeptsim.model.shape_functions import AxialModes, BendingModes, PinnedModes, clamped_free_coefficients, clamped_free_roots

__all__ = [
    "AxialModes", "BendingModes", "PinnedModes", "clamped_free_roots", "clamped_free_coefficients",
    "LinkModel", "link_model", "proximal_model", "distal_model",
    "Mechanism", "build_mechanism", "N_A", "N_P", "PASSIVE_NAMES", "LINK_NAMES",
    "rigid_configuration", "inertia_matrix", "inertia_gradient", "stiffness_matrix", "gravity_forces",
    "closure_residual", "closure_jacobians", "dependent_jacobians", "solve_passive",
    "frequency_mass_matrix", "parallel_measure",
    "ModalResult", "modal_matrices", "frequencies", "mode_shapes", "static_deflection", "reachable",
]
