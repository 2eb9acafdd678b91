"""Tests of the motion laws (section 3.2): boundary conditions, exact peaks, properties, bad input."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adeptsim.errors import InputError
from adeptsim.profile import LAWS, BangBang, Poly7, Trapezoid, get_law

SEEDED = settings(derandomize=True, max_examples=40, deadline=None)

taus = st.floats(1e-3, 0.5)
laws = st.one_of(st.just(Poly7()), st.just(BangBang()), taus.map(lambda tau: Trapezoid(tau)))


def test_registry():
    assert {"poly7", "trapezoid", "bangbang"} <= set(LAWS)  # + jerk_limited, time_optimal (issue 10)
    assert isinstance(get_law("trapezoid", accel_fraction=0.125), Trapezoid)
    assert get_law("trapezoid").accel_fraction == 0.25
    assert isinstance(get_law("poly7"), Poly7) and isinstance(get_law("bangbang"), BangBang)


def test_poly7_is_eq_3_20_to_3_22():
    eta = np.linspace(0, 1, 101)
    s, s1, s2, s3 = Poly7().evaluate(eta)
    np.testing.assert_allclose(s, -20 * eta**7 + 70 * eta**6 - 84 * eta**5 + 35 * eta**4, atol=1e-15)
    np.testing.assert_allclose(s1, -140 * eta**6 + 420 * eta**5 - 420 * eta**4 + 140 * eta**3, atol=1e-13)
    np.testing.assert_allclose(s2, -840 * eta**5 + 2100 * eta**4 - 1680 * eta**3 + 420 * eta**2, atol=1e-12)
    np.testing.assert_allclose(s3, -4200 * eta**4 + 8400 * eta**3 - 5040 * eta**2 + 840 * eta, atol=1e-11)


def test_poly7_table_3_2_boundary_conditions():
    s, s1, s2, s3 = Poly7().evaluate([0.0, 1.0])
    np.testing.assert_array_equal(s, [0.0, 1.0])
    np.testing.assert_allclose(np.concatenate([s1, s2, s3]), 0.0, atol=1e-11)


def test_bangbang_corrected_second_half():
    # eq. 3.26 printed "-2 (eta - 1)^2" for eta > 1/2; the law is 1 - 2 (eta - 1)^2
    s, s1, s2, _ = BangBang().evaluate([0.25, 0.75])
    np.testing.assert_allclose(s, [0.125, 0.875])
    np.testing.assert_allclose(s1, [1.0, 1.0])  # eq. 3.27
    np.testing.assert_allclose(s2, [4.0, -4.0])  # eq. 3.28


def test_trapezoid_eq_3_23_to_3_25():
    tau = 0.125
    kv, ka = 1 / (1 - tau), 1 / (1 - tau) / tau
    law = Trapezoid(tau)
    eta = np.array([0.05, 0.5, 0.95])
    s, s1, s2, s3 = law.evaluate(eta)
    np.testing.assert_allclose(s, [0.5 * 0.05**2 * ka, (0.5 - tau / 2) * kv, 1 - 0.5 * 0.05**2 * ka])
    np.testing.assert_allclose(s1, [0.05 * ka, kv, 0.05 * ka])
    np.testing.assert_allclose(s2, [ka, 0.0, -ka])  # eq. 3.25's printed "+k_a" in the last phase is a sign slip
    np.testing.assert_array_equal(s3, 0.0)
    np.testing.assert_allclose(law.breakpoints, [tau, 1 - tau])


def test_trapezoid_half_is_bangbang():
    eta = np.linspace(0, 1, 257)
    for a, b in zip(Trapezoid(0.5).evaluate(eta), BangBang().evaluate(eta)):
        np.testing.assert_allclose(a, b, atol=1e-14)


@pytest.mark.parametrize("law, eta, rate", [
    (Poly7(), 0.5, 35 / 16), (BangBang(), 0.5, 2.0),
    (Trapezoid(0.25), 0.25, 4 / 3), (Trapezoid(0.125), 0.125, 8 / 7),
])
def test_peak_rate_exact(law, eta, rate):
    e, r = law.peak_rate()
    assert e == pytest.approx(eta, abs=1e-14) and r == pytest.approx(rate, rel=1e-14)


def test_rest_outside_unit_interval():
    for law in (Poly7(), BangBang(), Trapezoid(0.2)):
        s, s1, s2, s3 = law.evaluate([-0.5, 1.5])
        np.testing.assert_array_equal(s, [0.0, 1.0])
        for x in (s1, s2, s3):
            np.testing.assert_array_equal(x, 0.0)


# ---- property tests ----------------------------------------------------------------------------

@SEEDED
@given(laws)
def test_boundary_values_and_monotone(law):
    s, s1, _, _ = law.evaluate([0.0, 1.0])
    assert s[0] == 0.0 and s[1] == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_allclose(s1, 0.0, atol=1e-12)
    eta = np.linspace(0, 1, 2001)
    s, s1, _, _ = law.evaluate(eta)
    assert np.all(np.diff(s) >= -1e-15) and np.all(s1 >= -1e-12)
    assert np.all((s >= -1e-15) & (s <= 1 + 1e-15))


@SEEDED
@given(laws, st.lists(st.floats(0.0, 1.0), min_size=1, max_size=30))
def test_derivatives_consistent(law, etas):
    h = 1e-5
    eta = np.clip(np.array(etas), 2 * h, 1 - 2 * h)
    cuts = np.concatenate([[0.0, 1.0], law.breakpoints])
    eta = eta[np.min(np.abs(eta[:, None] - cuts[None, :]), axis=1) > 3 * h]
    if eta.size == 0:
        return
    v = law.evaluate(eta)
    vp = law.evaluate(eta + h)
    vm = law.evaluate(eta - h)
    for i in range(3):  # central differences of s, s', s'' against s', s'', s'''
        scale = 1.0 + float(np.max(np.abs(v[i + 1])))
        np.testing.assert_allclose((vp[i] - vm[i]) / (2 * h), v[i + 1], atol=1e-7 * scale)


@SEEDED
@given(laws)
def test_position_and_rate_continuous_at_breakpoints(law):
    for k, b in enumerate(law.breakpoints):
        left = law.evaluate([b], piece=k)
        right = law.evaluate([b], piece=k + 1)
        assert left[0][0] == pytest.approx(right[0][0], abs=1e-14)
        assert left[1][0] == pytest.approx(right[1][0], abs=1e-12)


@SEEDED
@given(laws)
def test_rate_integrates_to_one(law):
    edges = np.concatenate([[0.0], law.breakpoints, [1.0]])
    x, w = np.polynomial.legendre.leggauss(8)  # exact for these piecewise polynomials
    total = 0.0
    for k, (a, b) in enumerate(zip(edges[:-1], edges[1:])):
        nodes = 0.5 * (a + b) + 0.5 * (b - a) * x
        total += 0.5 * (b - a) * np.dot(w, law.evaluate(nodes, piece=k)[1])
    assert total == pytest.approx(1.0, abs=1e-13)


# ---- bad inputs --------------------------------------------------------------------------------

@pytest.mark.parametrize("tau", [0.0, -0.1, 0.5000001, 0.6, float("nan"), float("inf"), "quarter", None])
def test_bad_accel_fraction(tau):
    with pytest.raises(InputError) as exc:
        get_law("trapezoid", accel_fraction=tau)
    assert exc.value.field == "accel_fraction"
    assert "(0, 0.5]" in exc.value.message or "0 < tau <= 0.5" in exc.value.message


@pytest.mark.parametrize("name, params, field", [
    ("cubic", {}, "law"),
    ("poly7", {"accel_fraction": 0.25}, "accel_fraction"),
    ("bangbang", {"accel_fraction": 0.25}, "accel_fraction"),
    ("trapezoid", {"tau": 0.25}, "tau"),
])
def test_bad_law(name, params, field):
    with pytest.raises(InputError) as exc:
        get_law(name, **params)
    assert exc.value.field == field
