"""Link mass and stiffness matrices (eqs. 2.9-2.19) against the printed eqs. 2.54-2.57."""

import numpy as np
import pytest
from scipy.integrate import quad

from adeptsim.model.links import distal_model, link_model, proximal_model
from adeptsim.model.shape_functions import TABLE_2_1, AxialModes, BendingModes
from adeptsim.robot import Robot

# module-scoped fixtures: the module's tests run on one xdist worker (make test: --dist loadgroup)
pytestmark = pytest.mark.xdist_group("test_model_links")

ROBOT = Robot()
L1, L2 = 0.24, 0.38079


@pytest.fixture(scope="module")
def prox():
    return proximal_model(ROBOT)


@pytest.fixture(scope="module")
def dist():
    return distal_model(ROBOT)


def test_link_masses(prox, dist):
    # Table 2.2: 0.6258 and 0.9928 kg
    assert prox.mass == pytest.approx(0.6258, abs=1e-4)
    assert dist.mass == pytest.approx(0.9928, abs=1e-4)


def test_bending_mass_matrix_eq_2_54(prox):
    M = prox.mass_matrix() / prox.mass
    l = L1
    # eq. 2.54, entries not involving the third mode (printed to 4 significant digits)
    assert M[0, 0] == M[1, 1] == 1.0
    assert M[0, 2] == 0.0  # delta_1 at q_e = 0
    assert M[1, 2] == pytest.approx(0.5 * l, rel=1e-12)
    assert M[2, 2] == pytest.approx(l**2 / 3, rel=1e-12)  # delta_2 = 0.333 l^2
    assert M[1, 3] == pytest.approx(1.067, abs=5e-4)
    assert M[1, 4] == pytest.approx(0.4260, abs=1.5e-4)
    assert M[2, 3] / l == pytest.approx(0.7748, abs=1e-4)
    assert M[2, 4] / l == pytest.approx(0.08905, abs=1e-4)
    assert M[3, 3] == pytest.approx(1.8564, abs=1e-3)  # printed 1.8564; exact a_1^2 = 1.85564
    assert M[4, 4] == pytest.approx(0.9641, abs=1e-4)
    np.testing.assert_allclose(M[3:, 3:] - np.diag(np.diag(M[3:, 3:])), 0.0, atol=1e-12)
    np.testing.assert_allclose(M[0, 3:], 0.0)
    # Erratum: eq. 2.54 leaves out the (6, 6) entry; it is a_3^2 = 1.0016 (delta_2 prints 1.006)
    assert M[5, 5] == pytest.approx(1.0016, abs=1e-4)
    # Erratum: the printed third-mode couplings 0.2586 and 0.03587 l come from the rounded
    # Table 2.1 coefficients; the exact mode gives 2 / (alpha_3 l) = 0.2546 and 0.03244 l
    assert M[1, 5] == pytest.approx(2 / 7.854757, rel=1e-6)
    # closed form: int xi phi_3 = phi_3''(0) / (alpha_3 l)^4 (phi'''' = (alpha_3 l)^4 phi integrated by
    # parts, free end) = 2 |a_3| / (alpha_3 l)^2 = 2 x 1.000777 / 7.854757^2 = 0.032442
    assert M[2, 5] / l == pytest.approx(0.03244, abs=1e-5)


def test_printed_third_mode_entries_come_from_rounded_table_2_1():
    a, b = zip(*TABLE_2_1)
    lm = link_model(L1, 0.035, 2710.0, 70e9, bending=BendingModes(3, alpha_l=b, a=a))
    M = lm.mass_matrix() / lm.mass
    assert M[1, 5] == pytest.approx(0.2586, abs=1e-4)  # eq. 2.54
    assert M[2, 5] / L1 == pytest.approx(0.03587, abs=1e-5)  # eq. 2.54
    assert M[5, 5] == pytest.approx(1.006, abs=5e-4)  # delta_2 of eq. 2.54
    # ... but not the 3952 of eq. 2.55 either (printed value unexplained; erratum).  3828 is
    # int (phi_3'')^2 of the rounded mode, by scipy quad (independent of the module's quadrature):
    a3, b3 = TABLE_2_1[2]

    def d2(x):  # phi_3'' of eq. 2.4 with the rounded Table 2.1 (a_3, alpha_3 l)
        return b3**2 * (-np.sin(b3 * x) - a3 * np.cos(b3 * x) - np.sinh(b3 * x) - a3 * np.cosh(b3 * x))

    assert quad(lambda x: d2(x) ** 2, 0.0, 1.0, epsabs=1e-10)[0] == pytest.approx(3828, abs=1)  # 3827.86
    assert lm.stiffness_integrals[2, 2] == pytest.approx(3828, abs=1)


def test_bending_stiffness_eq_2_55(prox):
    S = prox.stiffness_integrals
    assert S[0, 0] == pytest.approx(22.93, abs=0.015)
    assert S[1, 1] == pytest.approx(468.0, abs=0.1)
    # Erratum: eq. 2.55 prints 3952; the integral of the exact shape function is 3812
    # ((alpha_3 l)^4 a_3^2 = 3812.46)
    assert S[2, 2] == pytest.approx(7.854757**4 * 1.000777**2, rel=1e-5)
    assert S[2, 2] == pytest.approx(3812.46, abs=0.01)
    np.testing.assert_allclose(S - np.diag(np.diag(S)), 0.0, atol=1e-9)
    EI = 70e9 * np.pi * 0.035**4 / 64
    np.testing.assert_allclose(prox.stiffness, EI / L1**3 * S, rtol=1e-12)


def test_axial_mass_matrix_eq_2_56(dist):
    M = dist.mass_matrix() / dist.mass
    l = L2
    np.testing.assert_allclose(M[0, 3:], [0.6366, 0.2122, 0.1273], atol=5e-5)
    np.testing.assert_allclose(M[3:, 0], [0.6366, 0.2122, 0.1273], atol=5e-5)
    np.testing.assert_allclose(M[3:, 3:], 0.5 * np.eye(3), atol=1e-12)
    np.testing.assert_allclose(M[1, 3:], 0.0)
    np.testing.assert_allclose(M[2, 3:], 0.0, atol=1e-15)
    assert M[1, 2] == pytest.approx(0.5 * l)  # delta_1 at q_e = 0
    assert M[2, 2] == pytest.approx(l**2 / 3)
    # delta_1 = 0.5 l + 0.6366 q1 + 0.2122 q2 + 0.1273 q3 and
    # delta_2 = 0.333 l^2 + 0.8106 l q1 - 0.09006 l q2 + 0.03242 l q3 + 0.5 |q|^2
    q = np.array([1e-3, -2e-3, 3e-3])
    Mq = dist.mass_matrix(q) / dist.mass
    d1 = 0.5 * l + 0.6366 * q[0] + 0.2122 * q[1] + 0.1273 * q[2]
    d2 = l**2 / 3 + l * (0.8106 * q[0] - 0.09006 * q[1] + 0.03242 * q[2]) + 0.5 * q @ q
    assert Mq[1, 2] == pytest.approx(d1, abs=1e-7)
    assert Mq[2, 2] == pytest.approx(d2, abs=1e-7)


def test_axial_stiffness_eq_2_57(dist):
    np.testing.assert_allclose(np.diag(dist.stiffness_integrals), [1.23370, 11.1033, 30.8425], atol=5e-5)
    EA = 70e9 * np.pi * 0.035**2 / 4
    np.testing.assert_allclose(dist.stiffness, EA / L2 * dist.stiffness_integrals, rtol=1e-12)


def _direct_mass_matrix(length, mass, Phi_x, Phi_y, q, n=200):
    """m int N^T N dxi with N = [I | S p | Phi] built point by point (independent of links.py)."""
    x, w = np.polynomial.legendre.leggauss(n)
    x, w = 0.5 * (x + 1), 0.5 * w
    kx = Phi_x(x).shape[1] if Phi_x else 0
    ky = Phi_y(x).shape[1] if Phi_y else 0
    k = kx + ky
    M = np.zeros((3 + k, 3 + k))
    for xi, wi in zip(x, w):
        Phi = np.zeros((2, k))
        if kx:
            Phi[0, :kx] = Phi_x(np.array([xi]))[0]
        if ky:
            Phi[1, kx:] = Phi_y(np.array([xi]))[0]
        p = np.array([length * xi, 0.0]) + Phi @ q
        N = np.hstack([np.eye(2), np.array([[-p[1]], [p[0]]]), Phi])
        M += wi * N.T @ N
    return mass * M


@pytest.mark.parametrize("kind", ["bending", "axial", "both"])
def test_mass_matrix_with_deformation_matches_direct_integration(kind):
    rng = np.random.default_rng(1)
    nx, ny = {"bending": (0, 3), "axial": (3, 0), "both": (2, 3)}[kind]
    lm = link_model(0.3, 0.03, 2700.0, 70e9, n_axial=nx, n_bending=ny)
    q = 0.01 * rng.standard_normal(nx + ny)
    ref = _direct_mass_matrix(0.3, lm.mass, AxialModes(nx) if nx else None, BendingModes(ny) if ny else None, q)
    np.testing.assert_allclose(lm.mass_matrix(q), ref, rtol=1e-10, atol=1e-12)
    # batched call
    Q = np.stack([q, -q, 0 * q])
    Mb = lm.mass_matrix(Q)
    assert Mb.shape == (3, 3 + nx + ny, 3 + nx + ny)
    np.testing.assert_allclose(Mb[0], ref, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(Mb[2], lm.mass_matrix(), atol=1e-15)
    # symmetric positive definite
    assert np.all(np.linalg.eigvalsh(Mb) > 0)


@pytest.mark.parametrize("kind", [(0, 3), (3, 0), (2, 2)])
def test_mass_matrix_gradient_matches_finite_differences(kind):
    lm = link_model(0.3, 0.03, 2700.0, 70e9, n_axial=kind[0], n_bending=kind[1])
    q = np.linspace(-0.01, 0.02, lm.n_e)
    g = lm.mass_matrix_gradient(q)
    h = 1e-6
    for i in range(lm.n_e):
        dq = np.zeros(lm.n_e)
        dq[i] = h
        fd = (lm.mass_matrix(q + dq) - lm.mass_matrix(q - dq)) / (2 * h)
        np.testing.assert_allclose(g[i], fd, atol=1e-8)


def test_quadrature_is_converged_for_six_modes():
    a = link_model(0.24, 0.035, 2710.0, 70e9, n_bending=6)
    b = link_model(0.24, 0.035, 2710.0, 70e9, n_bending=6, n_quad=160)
    np.testing.assert_allclose(a.mass_matrix(), b.mass_matrix(), atol=1e-13)
    np.testing.assert_allclose(a.stiffness, b.stiffness, rtol=1e-12, atol=1e-12 * b.stiffness.max())


def test_first_moment_and_tip(prox):
    q = np.array([1e-3, 0.0, 0.0])
    c = prox.first_moment(q)
    assert c[0] == pytest.approx(L1 / 2)
    assert c[1] == pytest.approx(1e-3 * 2 / 1.875104, rel=1e-5)  # int phi_1 = 2 / (alpha_1 l)
    tip = prox.tip_displacement(q)
    assert tip[0] == 0.0 and tip[1] == pytest.approx(1e-3 * 2 * 1.362221, rel=1e-5)  # phi_1(1) = 2 |a_1|
