"""Tests of the geometric paths (section 3.1): reference values, invariants, properties, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.integrate import quad
from scipy.special import fresnel

from adeptsim.errors import InputError
from adeptsim.path import BLENDS, ClothoidBlend, CyclePath, LameBlend, PolarBlend, build_cycle
from adeptsim.path.clothoid import _f, admissible_e, fresnel_thesis, ray_ratio_limit
from adeptsim.reference import load

MM = 1e-3
SEEDED = settings(derandomize=True, max_examples=25, deadline=None,
                  suppress_health_check=[HealthCheck.too_slow])
BLENDED = ("lame", "clothoid", "polar")


# ---- reference values: Table 3.1 -----------------------------------------------------------

def test_registry_names():
    assert set(BLENDS) == {"lame", "clothoid", "polar", "sharp"}


def test_table_3_1_lame():
    # Table 3.1, "Lamé": d = e = 25 mm, m = 3
    ref = load()["table_3_1"]
    assert LameBlend(25 * MM, 25 * MM).length / MM == pytest.approx(ref["lame"], abs=0.01)
    assert build_cycle(blend="lame").blend_length / MM == pytest.approx(ref["lame"], abs=0.01)


def test_table_3_1_extended_lame():
    # Table 3.1, "Extended Lamé": d = 25, e = 44.5 mm (figure 3.6)
    ref = load()["table_3_1"]
    assert LameBlend(25 * MM, 44.5 * MM).length / MM == pytest.approx(ref["extended_lame"], abs=0.01)


def test_table_3_1_polar():
    # Table 3.1, "Polar": eq. 3.18 with R = d = 25 mm
    ref = load()["table_3_1"]
    assert PolarBlend(25 * MM, 25 * MM).length / MM == pytest.approx(ref["polar"], abs=0.01)


def test_table_3_1_symmetric_clothoid():
    # Table 3.1 prints 41.333 mm for the clothoid.  With the exact Fresnel integrals of eq. 3.2 the
    # symmetric pair of eq. 3.4 (d = e = 25 mm, alpha = pi/2) is sqrt(2) a = 41.998 mm long, and
    # 41.998 mm is what the total path lengths of Tables 4.3 and 4.12 imply (docs/thesis_account.md), so the
    # 41.333 of Table 3.1 is not reproduced on purpose.
    blend = ClothoidBlend(25 * MM, 25 * MM)
    assert blend.length / MM == pytest.approx(41.998, abs=0.01)
    c, s = fresnel_thesis(math.pi / 4)
    assert blend.length == pytest.approx(math.sqrt(2) * 25 * MM / (c + s), rel=1e-14)  # eq. 3.4
    assert abs(blend.length / MM - load()["table_3_1"]["clothoid"]) > 0.6  # the known discrepancy


def test_unsymmetric_clothoid_e44():
    """d = 25 mm, e = 44 mm.  56.7 mm is a REGRESSION VALUE (adeptsim's own 56.692 mm, rounded);
    the independent check is the total path length 0.3751 m of Table 4.12 (extended clothoid)."""
    length = ClothoidBlend(25 * MM, 44 * MM).length
    # REGRESSION VALUE: adeptsim's own output at commit b943c1f, not an independent reference
    assert length / MM == pytest.approx(56.7, abs=0.2)
    # Table 4.12: L_total = 400 mm - 2 (d + e) + 2 x blend, so blend = (0.3751 - 0.4 + 2 x 0.069) / 2
    # = 56.55 mm (printed to 0.1 mm of L_total; the same loose 0.2 mm)
    implied = (load()["table_4_12"]["total_path_length"][3] - 0.4 + 2 * (25 + 44) * MM) / 2
    assert length == pytest.approx(implied, abs=0.2 * MM)


def test_clothoid_ray_ratio_limit():
    # Eq. 3.12 at alpha = pi/2: k* = C(pi/2)/S(pi/2), so e_max = d k* = 44.488 mm for d = 25 mm.
    # Section 3.1.1 of the thesis: "If the vertical ray is chosen as d = h = 25mm, we can find
    # e = 44.5" -- the same limit, rounded.  An earlier estimate was "about 44.2 mm"; the root of eq. 3.11
    # exists for every e below 44.488 mm (checked here by the sign change of f, which is what the
    # existence argument rests on), so the project uses 44.488 mm and reports the difference.
    e_min, e_max = admissible_e(25 * MM)
    assert e_max / MM == pytest.approx(44.488, abs=0.001)
    assert e_max / MM == pytest.approx(44.5, abs=0.05)  # thesis text, section 3.1.1
    assert e_min == pytest.approx(25 * MM / ray_ratio_limit(), rel=1e-15)
    d = 25 * MM
    below, above = e_max * (1 - 1e-6), e_max * (1 + 1e-6)
    assert _f(0.0, d, below) < 0.0 < _f(math.pi / 2, d, below)
    assert _f(0.0, d, above) > 0.0 and _f(math.pi / 2, d, above) > 0.0
    near = ClothoidBlend(d, below)  # still a valid pair, one clothoid nearly vanishes
    # closed form of the limit: a single clothoid turning pi/2 over length L ends at
    # (L C_std(1), L S_std(1)) (scipy's Fresnel integrals), so d = L S_std(1): L = d / S_std(1) = 57.044 mm
    assert d / fresnel(1.0)[0] / MM == pytest.approx(57.04, abs=0.005)
    assert near.theta0 < 1e-5 and near.length / MM == pytest.approx(57.04, abs=0.01)
    with pytest.raises(InputError) as exc:
        ClothoidBlend(d, above)
    assert exc.value.field == "e"


def test_lame_length_against_quad():
    # independent arc length: scipy quad of |r'(phi)| from the printed tan-form eqs. 3.15-3.16
    d, e = 25 * MM, 44.5 * MM

    def speed(phi):  # x = d / g, y = e tan(phi) / g, g = (1 + tan^3 phi)^(1/3)
        t, sec2 = math.tan(phi), 1.0 / math.cos(phi) ** 2
        g = (1 + t**3) ** (1 / 3)
        dg = t**2 * sec2 / g**2
        return math.hypot(-d * dg / g**2, e * (sec2 / g - t * dg / g**2))

    ref, _ = quad(speed, 0, math.pi / 2 - 1e-9, epsabs=1e-14, epsrel=1e-13, limit=200)
    ref += d * 1e-9  # |r'| -> d as phi -> pi/2 in this (x <-> y swapped) form
    assert LameBlend(d, e).length == pytest.approx(ref, rel=1e-9)


def test_lame_noninteger_degree_against_quad():
    blend = LameBlend(25 * MM, 30 * MM, degree=2.5)
    ref, _ = quad(lambda p: float(blend._speed(np.array([p]))[0]), 0, math.pi / 2, epsabs=1e-16, epsrel=1e-14, limit=400)
    assert blend.length == pytest.approx(ref, rel=1e-12)


# ---- shapes of the single blends --------------------------------------------------------------

@pytest.mark.parametrize("blend", [LameBlend(25 * MM, 40 * MM), LameBlend(20 * MM, 20 * MM, degree=4.5),
                                   ClothoidBlend(25 * MM, 40 * MM), ClothoidBlend(25 * MM, 25 * MM),
                                   PolarBlend(25 * MM, 25 * MM)], ids=lambda b: f"{b.name}-{b.d:g}-{b.e:g}")
def test_blend_end_conditions(blend):
    p, t, k = blend.evaluate([0.0, blend.length])
    np.testing.assert_allclose(p, [[-blend.d, 0.0], [0.0, blend.e]], atol=1e-14)
    np.testing.assert_allclose(t, [[1.0, 0.0], [0.0, 1.0]], atol=1e-12)
    if not (isinstance(blend, LameBlend) and blend.degree == 2.0):
        np.testing.assert_allclose(k, 0.0, atol=1e-9)  # curvature-continuous with the legs


def test_blend_arc_length_inversion_is_exact():
    for blend in (LameBlend(25 * MM, 44.5 * MM), LameBlend(25 * MM, 25 * MM, degree=2.7), PolarBlend(25 * MM, 25 * MM)):
        s = np.linspace(0.0, blend.length, 2001)
        assert np.max(np.abs(blend.arc_length(blend.phi_of_s(s)) - s)) < 1e-15 * blend.length * 10


def test_lame_points_on_curve():
    d, e, m = 25 * MM, 44.5 * MM, 3.0
    blend = LameBlend(d, e, degree=m)
    p, _, _ = blend.evaluate(np.linspace(0, blend.length, 501))
    x, y = e - p[:, 1], p[:, 0] + d  # canonical -> quadrant frame
    np.testing.assert_allclose((x / e) ** m + (y / d) ** m, 1.0, atol=1e-13)  # eq. 3.14


def test_lame_degree_two_is_circle():
    R = 25 * MM
    blend = LameBlend(R, R, degree=2.0)
    assert blend.length == pytest.approx(math.pi * R / 2, rel=1e-14)
    _, _, k = blend.evaluate(np.linspace(0, blend.length, 11))
    np.testing.assert_allclose(k, 1 / R, rtol=1e-12)


def test_polar_points_on_curve():
    R = 25 * MM
    blend = PolarBlend(R, R)
    p, _, _ = blend.evaluate(np.linspace(0, blend.length, 501))
    x, y = R - p[:, 1], p[:, 0] + R
    phi = np.arctan2(y, x)
    rho = R * (1 + phi**2 / 2 - phi**3 / (np.pi / 2) + phi**4 / (np.pi**2 / 2))  # eq. 3.18 as printed
    np.testing.assert_allclose(np.hypot(x, y), rho, rtol=1e-13)


def test_clothoid_pair_closes_and_is_linear_in_curvature():
    d, e = 25 * MM, 40 * MM
    b = ClothoidBlend(d, e)
    c0, s0 = fresnel_thesis(b.theta0)
    c1, s1 = fresnel_thesis(b.theta1)
    assert b.a0 * c0 + b.a1 * s1 == pytest.approx(d, rel=1e-13)  # eq. 3.9 at alpha = pi/2
    assert b.a0 * s0 + b.a1 * c1 == pytest.approx(e, rel=1e-13)  # eq. 3.10 at alpha = pi/2
    assert b.a1 == pytest.approx(b.a0 * math.sqrt(b.theta1 / b.theta0), rel=1e-13)
    for lo, hi in ((0.0, b.length0), (b.length0, b.length)):
        s = np.linspace(lo, hi, 50)[1:-1]
        _, _, k = b.evaluate(s)
        np.testing.assert_allclose(np.diff(k, 2), 0.0, atol=1e-9 * k.max())
    # curvature continuous at P and the tangent angle turns theta0 in A0
    _, t, k = b.evaluate([b.length0 * (1 - 1e-12), b.length0 * (1 + 1e-12)])
    assert k[0] == pytest.approx(k[1], rel=1e-9)
    assert math.atan2(t[0, 1], t[0, 0]) == pytest.approx(b.theta0, abs=1e-9)


def test_unsymmetric_corners_are_mirror_images():
    path = build_cycle(blend="clothoid", d=20 * MM, e=35 * MM)
    sigma = np.linspace(0, path.length, 2001)
    p, t, k = path.evaluate(sigma)
    q, u, j = path.evaluate(path.length - sigma)
    xm = path.pick[0] + path.traverse / 2
    np.testing.assert_allclose(p[:, 0] - xm, -(q[:, 0] - xm), atol=1e-14)
    np.testing.assert_allclose(p[:, 1], q[:, 1], atol=1e-14)
    np.testing.assert_allclose(t, np.column_stack([u[:, 0], -u[:, 1]]), atol=1e-12)
    np.testing.assert_allclose(k, j, rtol=1e-10, atol=1e-9)


def test_sharp_cycle():
    path = build_cycle(pick=(0.1, 0.4), lift=0.02, traverse=0.3, blend="sharp", d=1.0, e=1.0)  # rays ignored
    assert path.blend_length == 0.0 and path.length == pytest.approx(0.34)
    np.testing.assert_allclose(path.junctions, [0.0, 0.02, 0.32, 0.34])
    sigma = np.linspace(0, path.length, 101)
    p, t, k = path.evaluate(sigma)
    assert np.all(k == 0.0)
    corner = path.evaluate([0.02])[0]
    np.testing.assert_allclose(corner, [[0.1, 0.38]], atol=1e-15)
    _, t0, _ = path.evaluate([0.02], segment=0)
    _, t1, _ = path.evaluate([0.02], segment=1)
    np.testing.assert_allclose(t0, [[0, -1]]), np.testing.assert_allclose(t1, [[1, 0]])


def test_full_rays_leave_no_straight_piece():
    path = build_cycle(lift=0.025, traverse=0.35, blend="lame", d=0.025, e=0.175)
    assert len(path.segments) == 2
    np.testing.assert_allclose(path.evaluate([0.0, path.length])[0], [[-0.175, 0.325], [0.175, 0.325]], atol=1e-14)


def test_lame_degree_two_has_curvature_jump():
    path = build_cycle(blend="lame", d=0.02, e=0.02, degree=2.0)
    j = path.junctions[1]
    k0 = path.evaluate([j], segment=0)[2][0]
    k1 = path.evaluate([j], segment=1)[2][0]
    assert k0 == 0.0 and k1 == pytest.approx(50.0)


# ---- property tests -----------------------------------------------------------------------------

@st.composite
def cycles(draw, blends=BLENDED):
    blend = draw(st.sampled_from(blends))
    x0 = draw(st.floats(-0.3, 0.3))
    y0 = draw(st.floats(0.1, 0.5))
    h = draw(st.floats(0.01, 0.06))
    L = draw(st.floats(0.1, 0.5))
    d = draw(st.floats(0.3, 1.0)) * h
    if blend == "polar":
        e = d
    elif blend == "clothoid":
        lo, hi = admissible_e(d)
        e = min(draw(st.floats(lo * 1.02, hi * 0.98)), L / 2)
    else:
        e = draw(st.floats(0.005, L / 2))
    degree = draw(st.sampled_from([3.0, 3.0, 4.0, 3.5])) if blend == "lame" else 3.0
    return build_cycle(pick=(x0, y0), lift=h, traverse=L, blend=blend, d=d, e=e, degree=degree)


@SEEDED
@given(cycles(blends=BLENDED + ("sharp",)))
def test_starts_at_pick_ends_at_place(path: CyclePath):
    p, t, _ = path.evaluate([0.0, path.length])
    np.testing.assert_allclose(p[0], path.pick, atol=1e-13)
    np.testing.assert_allclose(p[1], path.end_point, atol=1e-13)
    np.testing.assert_allclose(path.end_point, path.pick + [path.traverse, 0.0])
    np.testing.assert_allclose(t, [[0, -1], [0, 1]], atol=1e-12)  # lift towards the base, lower away
    assert path.junctions[0] == 0.0 and path.junctions[-1] == path.length


@SEEDED
@given(cycles())
def test_continuity_at_junctions(path: CyclePath):
    # position and tangent are continuous at every junction for every blend; curvature too for
    # the Lamé (m > 2), clothoid and polar blends (zero curvature at the blend ends)
    for i, sj in enumerate(path.junctions[1:-1]):
        p0, t0, k0 = path.evaluate([sj], segment=i)
        p1, t1, k1 = path.evaluate([sj], segment=i + 1)
        np.testing.assert_allclose(p0, p1, atol=1e-13)
        np.testing.assert_allclose(t0, t1, atol=1e-9)
        np.testing.assert_allclose(k0, k1, atol=1e-7)


@SEEDED
@given(cycles(), st.lists(st.floats(0.0, 1.0), min_size=1, max_size=20))
def test_unit_tangent_and_derivatives(path: CyclePath, fractions):
    h = 1e-6
    sigma = np.clip(np.array(fractions) * path.length, 2 * h, path.length - 2 * h)
    # keep central differences away from breakpoints (curvature kinks)
    near = np.min(np.abs(sigma[:, None] - path.breakpoints[None, :]), axis=1) < 3 * h
    sigma = sigma[~near]
    if sigma.size == 0:
        return
    p, t, k = path.evaluate(sigma)
    np.testing.assert_allclose(np.linalg.norm(t, axis=1), 1.0, atol=1e-14)
    pp, tp, _ = path.evaluate(sigma + h)
    pm, tm, _ = path.evaluate(sigma - h)
    np.testing.assert_allclose((pp - pm) / (2 * h), t, atol=1e-7)  # d position / d sigma = T
    ang = lambda v: np.arctan2(v[:, 1], v[:, 0])  # noqa: E731
    dang = np.angle(np.exp(1j * (ang(tp) - ang(tm)))) / (2 * h)  # d(tangent angle)/d sigma
    kmax = max(1.0, float(np.max(np.abs(k))))
    np.testing.assert_allclose(dang, k, atol=2e-6 * kmax)


@SEEDED
@given(cycles(), st.integers(1000, 5000))
def test_arc_length_parameterisation(path: CyclePath, n):
    # A chord spanning arc length ds of a curve with |kappa| <= K is at least
    # (2/K) sin(K ds/2) = ds (1 - K^2 ds^2/24 + ...) (Schur) and at most ds.
    sigma = np.linspace(0, path.length, n)
    p, _, _ = path.evaluate(sigma)
    chord = np.linalg.norm(np.diff(p, axis=0), axis=1)
    ds = sigma[1] - sigma[0]
    kmax = float(np.max(np.abs(path.evaluate(np.linspace(0, path.length, 20001))[2]))) * 1.01
    eps = 1e-15  # rounding of coordinates ~0.5 m
    assert np.all(chord <= ds + eps)
    assert np.all(chord >= ds * (1 - kmax**2 * ds**2 / 20) - eps)


# ---- bad inputs ----------------------------------------------------------------------------------

@pytest.mark.parametrize("kwargs, field", [
    (dict(blend="polar", d=0.025, e=0.02), "e"),
    (dict(blend="clothoid", d=0.025, e=0.045), "e"),
    (dict(blend="clothoid", d=0.025, e=0.012), "e"),
    (dict(blend="lame", d=0.03), "d"),
    (dict(blend="clothoid", d=0.03), "d"),
    (dict(blend="lame", e=0.18), "e"),
    (dict(blend="lame", d=0.0), "d"),
    (dict(blend="lame", e=-0.01), "e"),
    (dict(blend="lame", d=float("nan")), "d"),
    (dict(lift=0.0), "lift"),
    (dict(lift=-0.02), "lift"),
    (dict(traverse=0.0), "traverse"),
    (dict(traverse=float("inf")), "traverse"),
    (dict(pick=(0.0, float("nan"))), "pick"),
    (dict(pick=(0.0,)), "pick"),
    (dict(blend="bezier"), "blend"),
    (dict(blend="lame", degree=1.5), "degree"),
])
def test_bad_inputs(kwargs, field):
    with pytest.raises(InputError) as exc:
        build_cycle(**kwargs)
    assert exc.value.field == field


def test_clothoid_limit_message_names_largest_e():
    with pytest.raises(InputError) as exc:
        build_cycle(blend="clothoid", d=0.025, e=0.045)
    assert "largest admissible e" in exc.value.message and "0.04448 m" in exc.value.message
    ClothoidBlend(0.025, 0.04448)  # the value it names is admissible
