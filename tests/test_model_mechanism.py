"""Assembled mechanism: inertia (2.20-2.25), loop closure and Jacobians (2.86-2.96), M_freq (2.104)."""

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from adeptsim.errors import InputError, ReachError
from adeptsim.model import assembly as ma
from adeptsim.model import mechanism as mm
from adeptsim.model.modal import reachable
from adeptsim.robot import Link, Robot

ROBOT = Robot()
MECH = mm.build_mechanism(ROBOT)
POINTS = np.array([[0.5, 0.1], [0.4, 0.2], [0.35, 0.3], [0.3, 0.4], [0.2, 0.5], [0.0, 0.6], [-0.1, 0.25]])
RNG = np.random.default_rng(7)


def _deformed(n_pts=len(POINTS), scale=2e-4):
    qa, qp = mm.rigid_configuration(ROBOT, POINTS[:n_pts])
    qe = scale * RNG.standard_normal((n_pts, MECH.n_e))
    qp = mm.solve_passive(MECH, qa, qe, qp)
    return qa, qe, qp


def test_layout():
    assert MECH.n_e == 12 and MECH.n_q == 22
    assert [MECH.e_slices[k] for k in mm.LINK_NAMES] == [slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 12)]
    assert mm.PASSIVE_NAMES == ("x12", "y12", "q12", "x22", "y22", "q22", "x", "y")
    np.testing.assert_array_equal(MECH.link_index["12"], [14, 15, 16, 5, 6, 7])
    np.testing.assert_array_equal(MECH.link_index["21"], [-1, -1, 1, 8, 9, 10])
    r = Robot(proximal=Link(0.24, 0.035, 2), distal=Link(0.38079, 0.035, 4))
    m = mm.build_mechanism(r)
    assert m.n_e == 12 and m.e_slices["12"] == slice(2, 6) and m.e_slices["22"] == slice(8, 12)
    assert mm.build_mechanism(ROBOT) is MECH  # cached


def test_rigid_configuration_closes_the_loops():
    qa, qp = mm.rigid_configuration(ROBOT, POINTS)
    np.testing.assert_allclose(mm.closure_residual(MECH, qa, None, qp), 0.0, atol=1e-15)
    np.testing.assert_allclose(qp[:, 6:], POINTS)


def test_solve_passive_closes_deformed_loops():
    qa, qe, qp = _deformed()
    np.testing.assert_allclose(mm.closure_residual(MECH, qa, qe, qp), 0.0, atol=1e-13)


def test_closure_jacobians_are_derivatives_of_the_residual():
    qa, qe, qp = _deformed(scale=1e-3)
    A, B, C = mm.closure_jacobians(MECH, qa, qe, qp)
    h = 1e-7

    def fd(which, width):
        out = np.zeros((len(qa), 8, width))
        for i in range(width):
            args = [qa.copy(), qe.copy(), qp.copy()]
            k = {"a": 0, "e": 1, "p": 2}[which]
            plus, minus = [x.copy() for x in args], [x.copy() for x in args]
            plus[k][:, i] += h
            minus[k][:, i] -= h
            out[:, :, i] = (mm.closure_residual(MECH, *plus) - mm.closure_residual(MECH, *minus)) / (2 * h)
        return out

    np.testing.assert_allclose(A, fd("p", 8), atol=1e-8)
    np.testing.assert_allclose(B, fd("e", MECH.n_e), atol=1e-8)
    np.testing.assert_allclose(C, fd("a", 2), atol=1e-8)


def test_dependent_jacobians_give_passive_rates():
    qa, qe, qp = _deformed()
    Ja, Je = mm.dependent_jacobians(MECH, qa, qe, qp)
    # move along a random direction of the independent coordinates, re-close the loops
    h = 1e-6
    da, de = RNG.standard_normal((len(qa), 2)), 1e-3 * RNG.standard_normal((len(qa), MECH.n_e))
    p1 = mm.solve_passive(MECH, qa + h * da, qe + h * de, qp)
    p0 = mm.solve_passive(MECH, qa - h * da, qe - h * de, qp)
    pred = np.einsum("npa,na->np", Ja, da) + np.einsum("npe,ne->np", Je, de)
    np.testing.assert_allclose((p1 - p0) / (2 * h), pred, atol=1e-7)


def _kinetic_energy_direct(qa, qe, qp, qd, payload):
    """1/2 sum_j m_j int |r_dot|^2 dxi from point positions (finite-difference velocities)."""
    x, w = np.polynomial.legendre.leggauss(40)
    x, w = 0.5 * (x + 1), 0.5 * w
    from adeptsim.model.shape_functions import AxialModes, BendingModes

    bend = BendingModes(ROBOT.proximal.n_modes)(x)
    ax = AxialModes(ROBOT.distal.n_modes)(x)
    a = ROBOT.base_offset
    l1, l2 = ROBOT.proximal.length, ROBOT.distal.length

    def points(q):
        qa_, qe_, qp_ = q[:2], q[2:14], q[14:]
        out = []
        for base, th, qe1, l, kind in (
            ((-a, 0), qa_[0], qe_[0:3], l1, "b"), (qp_[0:2], qp_[2], qe_[3:6], l2, "x"),
            ((a, 0), qa_[1], qe_[6:9], l1, "b"), (qp_[3:5], qp_[5], qe_[9:12], l2, "x"),
        ):
            px = l * x + (ax @ qe1 if kind == "x" else 0.0)
            py = bend @ qe1 if kind == "b" else 0.0 * x
            c, s = np.cos(th), np.sin(th)
            out.append(np.column_stack([base[0] + c * px - s * py, base[1] + s * px + c * py]))
        return out, qp_[6:8]

    q = np.concatenate([qa, qe, qp])
    h = 1e-7
    (pp, Xp), (pm, Xm) = points(q + h * qd), points(q - h * qd)
    masses = [MECH.proximal.mass, MECH.distal.mass] * 2
    E = 0.0
    for m, a_, b_ in zip(masses, pp, pm):
        v = (a_ - b_) / (2 * h)
        E += 0.5 * m * np.sum(w * np.sum(v**2, axis=1))
    E += 0.5 * payload * np.sum(((Xp - Xm) / (2 * h)) ** 2)
    return E


def test_inertia_matrix_gives_the_kinetic_energy_of_the_links():
    qa, qe, qp = _deformed(3, scale=5e-3)
    M = ma.inertia_matrix(MECH, qa, qe, qp, payload=0.7)
    assert M.shape == (3, 22, 22)
    for k in range(3):
        qd = RNG.standard_normal(22)
        E = 0.5 * qd @ M[k] @ qd
        assert E == pytest.approx(_kinetic_energy_direct(qa[k], qe[k], qp[k], qd, 0.7), rel=1e-7)


def test_frequency_mass_matrix_equals_eq_2_104():
    qa, qe, qp = _deformed()
    M = ma.inertia_matrix(MECH, qa, qe, qp, payload=2.0)
    _, Je = mm.dependent_jacobians(MECH, qa, qe, qp)
    e, p = MECH.e_slice, MECH.p_slice
    Mee, Mep, Mpe, Mpp = M[:, e, e], M[:, e, p], M[:, p, e], M[:, p, p]
    JeT = np.swapaxes(Je, 1, 2)
    ref = Mee + JeT @ Mpe + Mep @ Je + JeT @ Mpp @ Je  # eq. 2.104
    np.testing.assert_allclose(ma.frequency_mass_matrix(MECH, qa, qe, qp, payload=2.0), ref, atol=1e-13)


def test_inertia_gradient_matches_finite_differences():
    qa, qe, qp = _deformed(2, scale=3e-3)
    dM = ma.inertia_gradient(MECH, qa, qe, qp)
    h = 1e-6
    q = np.concatenate([qa, qe, qp], axis=1)
    for k in range(22):
        dq = np.zeros(22)
        dq[k] = h
        qp_, qm_ = q + dq, q - dq
        fd = (ma.inertia_matrix(MECH, qp_[:, :2], qp_[:, 2:14], qp_[:, 14:])
              - ma.inertia_matrix(MECH, qm_[:, :2], qm_[:, 2:14], qm_[:, 14:])) / (2 * h)
        np.testing.assert_allclose(dM[:, k], fd, atol=1e-8, err_msg=f"coordinate {k}")


def test_gravity_forces_are_minus_the_potential_gradient():
    qa, qe, qp = _deformed(2, scale=3e-3)
    g = np.array([0.3, 9.81])
    Q = ma.gravity_forces(MECH, qa, qe, qp, g, payload=1.5)
    # V_g = -sum m g.(r_A + R c) - m_tool g.X, r_A of the proximal links fixed
    def V(q):
        qe_, qp_ = q[:, 2:14], q[:, 14:]
        out = -1.5 * qp_[:, 6:8] @ g
        for name in mm.LINK_NAMES:
            link, idx = MECH.link(name), MECH.link_index[name]
            th = q[:, idx[2]]
            c = link.first_moment(qe_[:, MECH.e_slices[name]])
            rc = np.column_stack([np.cos(th) * c[:, 0] - np.sin(th) * c[:, 1], np.sin(th) * c[:, 0] + np.cos(th) * c[:, 1]])
            rA = q[:, idx[:2]] if idx[0] >= 0 else np.zeros((len(q), 2))
            out -= link.mass * (rA + rc) @ g
        return out
    q = np.concatenate([qa, qe, qp], axis=1)
    h = 1e-6
    for k in range(22):
        dq = np.zeros(22)
        dq[k] = h
        np.testing.assert_allclose(Q[:, k], -(V(q + dq) - V(q - dq)) / (2 * h), atol=1e-6)


reach_x = st.floats(-0.48, 0.48)
reach_y = st.floats(0.02, 0.6)


@settings(max_examples=40, derandomize=True, deadline=None)
@given(reach_x, reach_y, st.floats(0.0, 20.0))
def test_m_freq_and_k_are_spd(x, y, tool):
    X = np.array([[x, y]])
    assume(reachable(ROBOT, X)[0])
    qa, qp = mm.rigid_configuration(ROBOT, X)
    A, _, _ = mm.closure_jacobians(MECH, qa, None, qp)
    assume(mm.parallel_measure(A)[0] > 1e-3)
    Mf = ma.frequency_mass_matrix(MECH, qa, None, qp, tool)[0]
    np.testing.assert_allclose(Mf, Mf.T, atol=1e-14)
    assert np.linalg.eigvalsh(Mf).min() > 0
    K = ma.stiffness_matrix(MECH)
    np.testing.assert_allclose(K, K.T, rtol=0, atol=1e-12 * np.abs(K).max())
    assert np.linalg.eigvalsh(K).min() > 0
    M = ma.inertia_matrix(MECH, qa, None, qp, tool)[0]
    np.testing.assert_allclose(M, M.T, atol=1e-14)
    assert np.linalg.eigvalsh(M).min() >= -1e-12  # semi-definite: massless X without a tool


def test_type_ii_singularity_raises():
    # a wider robot in which the distal links can align: elbows at (-0.2, 0.24) and
    # (0.2, 0.24), X = (0, 0.24) between them (q12 = 0, q22 = pi)
    r = Robot(base_offset=0.2, distal=Link(0.2, 0.035, 3))
    m = mm.build_mechanism(r)
    qa = np.array([[np.pi / 2, np.pi / 2]])
    qp = np.array([[-0.2, 0.24, 0.0, 0.2, 0.24, np.pi, 0.0, 0.24]])
    np.testing.assert_allclose(mm.closure_residual(m, qa, None, qp), 0.0, atol=1e-15)
    assert mm.parallel_measure(mm.closure_jacobians(m, qa, None, qp)[0])[0] < 1e-12
    with pytest.raises(ReachError, match="type II"):
        mm.dependent_jacobians(m, qa, None, qp)


def test_bad_inputs():
    qa, qp = mm.rigid_configuration(ROBOT, POINTS[:2])
    with pytest.raises(InputError):
        ma.inertia_matrix(MECH, qa, np.zeros((2, 5)), qp)
    with pytest.raises(InputError):
        ma.inertia_matrix(MECH, qa, None, qp[:1])
    with pytest.raises(InputError):
        ma.inertia_matrix(MECH, qa, None, qp, payload=-1.0)
    with pytest.raises(ReachError):
        mm.rigid_configuration(ROBOT, [[2.0, 0.0]])
