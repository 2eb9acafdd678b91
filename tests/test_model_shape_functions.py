"""Shape functions of section 2.1.3: eqs. 2.4 (clamped-free bending) and 2.5 (fixed-free axial)."""

import numpy as np
import pytest

from adeptsim.errors import InputError
from adeptsim.model.shape_functions import (
    TABLE_2_1,
    AxialModes,
    BendingModes,
    clamped_free_coefficients,
    clamped_free_roots,
)

XI = np.linspace(0.0, 1.0, 201)


def test_roots_match_table_2_1():
    # Table 2.1: alpha_k l = 1.8751, 4.6941, 7.8548; a_k = -1.3622, -0.98186, -1.0008 (rounded)
    b = clamped_free_roots(3)
    a = clamped_free_coefficients(b)
    for k, (a_ref, b_ref) in enumerate(TABLE_2_1):
        assert b[k] == pytest.approx(b_ref, abs=6e-5)
        assert a[k] == pytest.approx(a_ref, abs=6e-5)


def test_roots_solve_frequency_equation_for_many_modes():
    b = clamped_free_roots(10)
    assert np.all(np.diff(b) > 0)
    np.testing.assert_allclose(np.cos(b) + 1.0 / np.cosh(b), 0.0, atol=1e-14)
    # asymptotically (2k - 1) pi / 2
    assert b[-1] == pytest.approx(19 * np.pi / 2, abs=1e-7)


@pytest.mark.parametrize("n", [1, 3, 8])
def test_bending_boundary_conditions(n):
    m = BendingModes(n)
    ends = np.array([0.0, 1.0])
    np.testing.assert_allclose(m(ends, 0)[0], 0.0, atol=1e-12)  # clamped: phi(0) = 0
    np.testing.assert_allclose(m(ends, 1)[0], 0.0, atol=1e-12)  # phi'(0) = 0
    scale = m.alpha_l**3
    np.testing.assert_allclose(m(ends, 2)[1] / scale, 0.0, atol=1e-11)  # free: phi''(1) = 0
    np.testing.assert_allclose(m(ends, 3)[1] / scale, 0.0, atol=1e-11)  # phi'''(1) = 0
    # thesis normalisation: phi_k(1) = 2 (-1)^(k+1) |a_k|
    k = np.arange(1, n + 1)
    np.testing.assert_allclose(m(ends)[1], 2 * (-1.0) ** (k + 1) * np.abs(m.a), rtol=1e-10)


def test_bending_satisfies_beam_equation_and_is_orthogonal():
    m = BendingModes(6)
    # phi'''' = (alpha l)^4 phi
    np.testing.assert_allclose(m(XI, 4), m.alpha_l**4 * m(XI), atol=1e-9 * m.alpha_l.max() ** 4)
    x, w = np.polynomial.legendre.leggauss(80)
    x, w = 0.5 * (x + 1), 0.5 * w
    P, P2 = m(x), m(x, 2)
    G = P.T @ (w[:, None] * P)
    np.testing.assert_allclose(G, np.diag(m.a**2), atol=1e-12)  # int phi^2 = a_k^2
    S = P2.T @ (w[:, None] * P2)
    np.testing.assert_allclose(S, np.diag(m.alpha_l**4 * m.a**2), rtol=1e-12, atol=1e-9 * S.max())


@pytest.mark.parametrize("family", [BendingModes(4), AxialModes(4)])
def test_derivatives_match_finite_differences(family):
    h = 1e-6
    x = np.linspace(0.05, 0.95, 19)
    for d in range(3):
        fd = (family(x + h, d) - family(x - h, d)) / (2 * h)
        np.testing.assert_allclose(family(x, d + 1), fd, rtol=1e-6, atol=1e-5 * np.abs(fd).max())


def test_axial_modes():
    m = AxialModes(5)
    ends = np.array([0.0, 1.0])
    np.testing.assert_allclose(m(ends)[0], 0.0, atol=1e-15)  # fixed
    np.testing.assert_allclose(m(ends, 1)[1], 0.0, atol=1e-12)  # free (stress-free)
    np.testing.assert_allclose(m(ends)[1], (-1.0) ** np.arange(5), atol=1e-15)


def test_rounded_table_parameters_can_be_used():
    a, b = zip(*TABLE_2_1)
    m = BendingModes(3, alpha_l=b, a=a)
    assert m.a[2] == -1.0008
    # with the rounded a_3 the free-end moment is no longer zero (the source of the printed
    # 0.2586 / 0.03587 / 1.006 of eq. 2.54, see test_model_links)
    assert abs(m(np.array([1.0]), 2)[0, 2]) > 1.0


def test_bad_inputs():
    with pytest.raises(InputError):
        BendingModes(0)
    with pytest.raises(InputError):
        AxialModes(2)(XI, derivative=-1)
    with pytest.raises(InputError):
        BendingModes(2, alpha_l=[1.0])
    with pytest.raises(InputError):
        BendingModes(2)(np.zeros((2, 2)))


def test_bracketed_root_agrees_with_scipy_brentq():
    """adeptsim.roots (bisection, kept off scipy.optimize for the import time) against brentq."""
    from scipy.optimize import brentq

    from adeptsim.roots import bracketed_root

    def g(b):
        return np.cos(b) + 1.0 / np.cosh(b)

    for k in range(1, 7):
        a, b = (k - 1) * np.pi, k * np.pi
        assert abs(bracketed_root(g, a, b) - brentq(g, a, b, xtol=1e-15, rtol=4 * np.finfo(float).eps)) <= 4e-15 * b
    assert bracketed_root(lambda x: x ** 3 - 2.0, 0.0, 2.0) == pytest.approx(2.0 ** (1 / 3), rel=1e-15)


def test_vectorised_bisection_finds_the_scalar_roots_exactly():
    """roots.bracketed_roots runs bracketed_root's bisection on many brackets at once: each
    root must be bit for bit the scalar one (and a root of the function, against brentq)."""
    from scipy.optimize import brentq

    from adeptsim.roots import bracketed_root, bracketed_roots

    c = np.array([0.1, 0.5, 2.0, 3.0, 1e-6])             # roots of x^3 + x - c on [0, 2]
    many = bracketed_roots(lambda x, i: x**3 + x - c[i], np.zeros(c.size), np.full(c.size, 2.0))
    for ck, r in zip(c, many):
        assert r == bracketed_root(lambda x: x**3 + x - ck, 0.0, 2.0)
        assert abs(r - brentq(lambda x: x**3 + x - ck, 0.0, 2.0, xtol=1e-15)) < 1e-14
    # a root at a bracket's end is returned as that end
    assert list(bracketed_roots(lambda x, i: x - np.array([0.0, 1.0])[i], [0.0, 0.0], [1.0, 1.0])) == [0.0, 1.0]
