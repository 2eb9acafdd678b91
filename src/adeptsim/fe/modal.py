"""Natural frequencies of the FE five-bar with locked motors, and a label for each mode.

The mass matrix ``M``, the tangent stiffness ``K`` (the Jacobian of the ODE2 right-hand
side) and the constraint Jacobian ``C`` are taken from Exudyn's static solver at the
reference pose (the route of ``exudyn.solver.ComputeODE2Eigenvalues``); the motion is
restricted to the null space ``N`` of ``C`` (:func:`scipy.linalg.null_space`), and
``N^T K N v = omega^2 N^T M N v`` is solved with :func:`scipy.linalg.eigh`, which also gives
the mode shapes ``u = N v`` that Exudyn's own routine does not return with constraints.

Classification of a mode ``u``: its strain energy, element by element, split into the bending
energy of the proximal links, that of the distal links and the axial energy of all links
(:func:`classify`); the label is the largest share.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from adeptsim.fe.model import LINKS, FiveBarFE

__all__ = ["fe_modes", "CLASSES"]

CLASSES = ("proximal bending", "distal bending", "axial")


def _matrices(fe: FiveBarFE):
    import exudyn as exu

    mbs = fe.mbs
    settings = exu.SimulationSettings()
    settings.solution.file.write = False      # else Exudyn writes solution/ into the working folder
    settings.staticSolver.verboseMode = 0
    quiet = exu.config.printToConsole
    exu.config.printToConsole = False
    solver = exu.MainSolverStatic()
    solver.InitializeSolver(mbs, settings)
    n2, nae = solver.GetODE2size(), solver.GetAEsize()
    solver.ComputeMassMatrix(mbs)
    M = np.array(solver.GetSystemMassMatrix())
    solver.ComputeJacobianODE2RHS(mbs, scalarFactor_ODE2=-1, scalarFactor_ODE2_t=0, scalarFactor_ODE1=0)
    solver.ComputeJacobianAE(mbs, scalarFactor_ODE2=1.0, scalarFactor_ODE2_t=0.0, scalarFactor_ODE1=0.0,
                             velocityLevel=False)
    J = np.array(solver.GetSystemJacobian())
    solver.FinalizeSolver(mbs, settings)
    exu.config.printToConsole = quiet
    K = J[:n2, :n2]
    C = J[n2:n2 + nae, :n2]
    return M, K, C


def _node_index(fe: FiveBarFE) -> dict:
    """``{node: first ODE2 index}`` of every node that has ODE2 coordinates."""
    out = {}
    for name in LINKS:
        for n in fe.link_nodes[name]:
            out[n] = fe.mbs.GetNodeODE2Index(n)
    if fe.payload_node is not None:
        out[fe.payload_node] = fe.mbs.GetNodeODE2Index(fe.payload_node)
    return out


def _hermite_bending(L: float) -> np.ndarray:
    """Stiffness of ``int w''^2`` for a cubic Hermite element in ``(w0, w0', w1, w1')``, divided by EI."""
    return np.array([[12, 6 * L, -12, 6 * L], [6 * L, 4 * L * L, -6 * L, 2 * L * L],
                     [-12, -6 * L, 12, -6 * L], [6 * L, 2 * L * L, -6 * L, 4 * L * L]]) / L**3


def classify(fe: FiveBarFE, U: np.ndarray, robot) -> tuple[list[str], np.ndarray]:
    """Label of each mode (columns of ``U``) and its strain-energy shares ``(n_modes, 3)``.

    Linearised element by element: the transverse displacement ``w = n . u`` and slope
    ``w' = n . du'`` at the nodes give the bending energy ``EI/2 [w]^T k_H [w]`` (cubic
    Hermite, the ANCF position field), the axial stretch ``d . (u_1 - u_0)`` the axial energy
    ``EA/(2 L_e) (d . du)^2``.  Shares in ``CLASSES`` order: proximal bending, distal bending,
    axial (all links).
    """
    idx = {}
    for name in LINKS:
        for n in fe.link_nodes[name]:
            idx[n] = fe.mbs.GetNodeODE2Index(n)
    E = robot.youngs_modulus
    shares = np.zeros((U.shape[1], 3))
    for name in LINKS:
        link = robot.proximal if name[1] == "1" else robot.distal
        d = fe.link_dirs[name]
        nrm = np.array([-d[1], d[0]])
        nodes = fe.link_nodes[name]
        Le = link.length / fe.n_elements
        kH = E * link.second_moment * _hermite_bending(Le)
        for n0, n1 in zip(nodes[:-1], nodes[1:]):
            i0, i1 = idx[n0], idx[n1]
            w = np.stack([nrm @ U[i0:i0 + 2], nrm @ U[i0 + 2:i0 + 4], nrm @ U[i1:i1 + 2], nrm @ U[i1 + 2:i1 + 4]])
            bend = 0.5 * np.einsum("ik,ij,jk->k", w, kH, w)
            stretch = d @ (U[i1:i1 + 2] - U[i0:i0 + 2])
            axial = 0.5 * E * link.area / Le * stretch**2
            shares[:, 0 if name[1] == "1" else 1] += bend
            shares[:, 2] += axial
    shares /= np.maximum(shares.sum(axis=1, keepdims=True), 1e-300)
    return [CLASSES[int(k)] for k in np.argmax(shares, axis=1)], shares


def fe_modes(fe: FiveBarFE, robot, n: int = 6) -> dict:
    """Lowest ``n`` natural frequencies [Hz] of ``fe`` with locked motors, their labels and shares."""
    M, K, C = _matrices(fe)
    N = scipy.linalg.null_space(C)
    Mr, Kr = N.T @ M @ N, N.T @ K @ N
    Mr, Kr = 0.5 * (Mr + Mr.T), 0.5 * (Kr + Kr.T)
    w2, V = scipy.linalg.eigh(Kr, Mr, subset_by_index=[0, n - 1])
    U = N @ V
    labels, shares = classify(fe, U, robot)
    return {
        "frequencies_hz": np.sqrt(np.abs(w2)) / (2 * np.pi),
        "labels": labels,
        "shares": shares,
        "n_dof": int(N.shape[1]),
    }
