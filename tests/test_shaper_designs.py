"""Shaper designs against their defining properties and Klipper's table (issue "Shaping
defaults and details"): damped EI and two-hump EI, MZV, the residual formula of the module
doc, the default shaping space, and the order of the modes of a time-varying convolution.

The references are independent of the code: the residual vibration of Singer and Seering
(1990) written out here, the undamped closed forms, the values of Klipper's
``klippy/extras/shaper_defs.py`` (Singhose's polynomial fits in the damping ratio; the
coefficients below are copied from it), and scalar oscillators integrated here.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from adeptsim.errors import InputError
from adeptsim.profile import BangBang, Poly7, get_shaper, sensitivity, shape_law
from adeptsim.profile.shapers import V_TOL

ZETAS = [0.0, 0.05, 0.1]


def residual(sh, r, zeta):
    """Singer and Seering (1990): V = exp(-zeta w t_N) sqrt(C^2 + S^2), C = sum A_i
    exp(zeta w t_i) cos(w_d t_i), S likewise with sin, for a mode at w = r w_design (w_design
    = 1: the times are t_i = theta_i / sqrt(1 - zeta_s^2) in radians of the natural frequency)."""
    t = np.asarray(sh.phases) / math.sqrt(1.0 - sh.damping_ratio**2)
    w, wd = r, r * math.sqrt(1.0 - zeta**2)
    z = np.sum(np.asarray(sh.amplitudes) * np.exp(zeta * w * t) * np.exp(1j * wd * t))
    return math.exp(-zeta * w * t[-1]) * abs(z)


def slope(sh, r, zeta, h=1e-6):
    return (residual(sh, r + h, zeta) - residual(sh, r - h, zeta)) / (2 * h)


def vmin(sh, lo, hi, zeta):
    """The minimum of V in [lo, hi]: located by Brent's method (to ~1e-8 in r), then the
    distance from the origin of the complex sum's tangent line there (exact to ~1e-16 for a
    sum that passes through zero, where V is |r - r_0| times a slope and the located point
    alone would read ~1e-9)."""
    r0 = minimize_scalar(lambda r: residual(sh, r, zeta), bounds=(lo, hi), method="bounded",
                         options={"xatol": 1e-13}).x
    t = np.asarray(sh.phases) / math.sqrt(1.0 - sh.damping_ratio**2)
    b = math.sqrt(1.0 - zeta**2)
    z = lambda r: np.sum(np.asarray(sh.amplitudes) * np.exp((zeta + 1j * b) * r * t))  # noqa: E731
    h = 1e-6
    z0, dz = z(r0), (z(r0 + h) - z(r0 - h)) / (2 * h)
    return r0, math.exp(-zeta * r0 * t[-1]) * abs((z0 * np.conj(dz)).imag) / abs(dz)


def vmax(sh, lo, hi, zeta):
    res = minimize_scalar(lambda r: -residual(sh, r, zeta), bounds=(lo, hi), method="bounded",
                          options={"xatol": 1e-11})
    return res.x, -res.fun


# --- the residual formula of the module doc is the one sensitivity computes -------------

@pytest.mark.parametrize("name", ["zv", "zvd", "mzv", "ei", "2hump_ei"])
@pytest.mark.parametrize("design, mode", [(0.0, 0.0), (0.05, 0.05), (0.1, 0.02), (0.0, 0.1)])
def test_sensitivity_is_singer_seering(name, design, mode):
    sh = get_shaper(name, design)
    r = np.linspace(0.5, 1.6, 23)
    np.testing.assert_allclose(sensitivity(sh, r, mode), [residual(sh, x, mode) for x in r], rtol=1e-12, atol=1e-15)


# --- EI: V = V_tol with dV/dr = 0 at r = 1, V = 0 on either side --------------------------

@pytest.mark.parametrize("zeta", ZETAS)
def test_ei_defining_property(zeta):
    sh = get_shaper("ei", zeta)
    assert math.isclose(sh.amplitudes.sum(), 1.0, rel_tol=1e-14) and np.all(sh.amplitudes > 0)
    assert abs(residual(sh, 1.0, zeta) - V_TOL) < 1e-10          # the hump is V_tol ...
    assert abs(slope(sh, 1.0, zeta)) < 1e-6                       # ... and sits at r = 1
    r_l, v_l = vmin(sh, 0.75, 0.98, zeta)
    r_h, v_h = vmin(sh, 1.02, 1.3, zeta)
    assert v_l < 1e-12 and v_h < 1e-12                            # zero vibration on both sides
    r = np.linspace(r_l, r_h, 4001)
    assert np.max(sensitivity(sh, r, zeta)) <= V_TOL + 1e-10      # V <= V_tol between the zeros
    if zeta == 0.0:  # Singhose et al. 1994: zeros where cos(pi r) = -(1 - V)/(1 + V)
        assert math.isclose(r_l, math.acos(-(1 - V_TOL) / (1 + V_TOL)) / math.pi, abs_tol=1e-7)


# --- 2-hump EI: V = 0 at r = 1, humps of V_tol with dV/dr = 0, outer zeros ----------------

@pytest.mark.parametrize("zeta", ZETAS)
def test_two_hump_ei_defining_property(zeta):
    sh = get_shaper("2hump_ei", zeta)
    assert math.isclose(sh.amplitudes.sum(), 1.0, rel_tol=1e-14) and np.all(sh.amplitudes > 0)
    assert residual(sh, 1.0, zeta) < 1e-10                        # the dip is on the design frequency
    r_a, v_a = vmax(sh, 0.7, 0.99, zeta)
    r_b, v_b = vmax(sh, 1.01, 1.3, zeta)
    assert abs(v_a - V_TOL) < 1e-9 and abs(v_b - V_TOL) < 1e-9    # both humps are V_tol ...
    assert abs(slope(sh, r_a, zeta)) < 1e-5 and abs(slope(sh, r_b, zeta)) < 1e-5  # ... and flat
    r_l, v_l = vmin(sh, 0.5, r_a, zeta)
    r_h, v_h = vmin(sh, r_b, 1.6, zeta)
    assert v_l < 1e-12 and v_h < 1e-12                            # outer zeros
    assert np.max(sensitivity(sh, np.linspace(r_l, r_h, 4001), zeta)) <= V_TOL + 1e-9


def test_undamped_ei_designs_are_the_closed_forms():
    v = V_TOL
    ei = get_shaper("ei", 0.0)
    np.testing.assert_allclose(ei.amplitudes, [(1 + v) / 4, (1 - v) / 2, (1 + v) / 4], rtol=0, atol=1e-12)
    np.testing.assert_allclose(ei.phases, [0, math.pi, 2 * math.pi], rtol=0, atol=1e-12)
    X = (v * v * (math.sqrt(1 - v * v) + 1)) ** (1 / 3)
    a1 = (3 * X * X + 2 * X + 3 * v * v) / (16 * X)  # Singhose et al. 1997
    h2 = get_shaper("2hump_ei", 0.0)
    np.testing.assert_allclose(h2.amplitudes, [a1, 0.5 - a1, 0.5 - a1, a1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(h2.phases, [0, math.pi, 2 * math.pi, 3 * math.pi], rtol=0, atol=1e-12)
    # the damped designs are continuous at zeta = 0 (the closed form is their limit)
    for name, ref in (("ei", ei), ("2hump_ei", h2)):
        near = get_shaper(name, 1e-7)
        np.testing.assert_allclose(near.amplitudes, ref.amplitudes, atol=1e-6)
        np.testing.assert_allclose(near.phases, ref.phases, atol=1e-6)


# --- Klipper's table (Singhose's fits) ----------------------------------------------------

def klipper_ei(zeta, v=V_TOL):
    """get_ei_shaper: amplitudes and times in damped periods t_d (t_3 = t_d)."""
    a1 = (0.24968 + 0.24961 * v) + ((0.80008 + 1.23328 * v) + (0.49599 + 3.17316 * v) * zeta) * zeta
    a3 = (0.25149 + 0.21474 * v) + ((-0.83249 + 1.41498 * v) + (0.85181 - 4.90094 * v) * zeta) * zeta
    t2 = 0.4999 + (((0.46159 + 8.57843 * v) * v) + (((4.26169 - 108.644 * v) * v)
                                                     + ((1.75601 + 336.989 * v) * v) * zeta) * zeta) * zeta
    return np.array([a1, 1 - a1 - a3, a3]), np.array([0.0, t2, 1.0])


def klipper_2hump(zeta):
    """get_2hump_ei_shaper: amplitudes and times in undamped periods, cubic in zeta."""
    t = [[0., 0., 0., 0.], [0.49890, 0.16270, -0.54262, 6.16180],
         [0.99748, 0.18382, -1.58270, 8.17120], [1.49920, -0.09297, -0.28338, 1.85710]]
    a = [[0.16054, 0.76699, 2.26560, -1.22750], [0.33911, 0.45081, -2.58080, 1.73650],
         [0.34089, -0.61533, -0.68765, 0.42261], [0.15997, -0.60246, 1.00280, -0.93145]]
    poly = lambda c: sum(ck * zeta**k for k, ck in enumerate(c))  # noqa: E731
    return np.array([poly(c) for c in a]), np.array([poly(c) for c in t])


@pytest.mark.parametrize("zeta", ZETAS)
def test_ei_matches_klipper(zeta):
    sh = get_shaper("ei", zeta)
    A, t = klipper_ei(zeta)
    np.testing.assert_allclose(sh.amplitudes, A, atol=1e-3)  # the fits are good to ~1e-3
    # Klipper places the last impulse at exactly t_d (its hump then sits at r = 0.996 for
    # zeta = 0.1); ours puts the hump on r = 1, the same shaper stretched: compare t_2 / t_3
    assert math.isclose(sh.phases[1] / sh.phases[2], t[1], abs_tol=5e-4)
    assert abs(sh.phases[2] / (2 * math.pi) - 1.0) < 5e-3


@pytest.mark.parametrize("zeta", ZETAS)
def test_two_hump_ei_matches_klipper(zeta):
    sh = get_shaper("2hump_ei", zeta)
    A, t = klipper_2hump(zeta)
    np.testing.assert_allclose(sh.amplitudes, A, atol=1.5e-3)  # the fit is 1.1e-3 off the closed form at 0
    times = sh.phases / math.sqrt(1 - zeta**2) / (2 * math.pi)  # in undamped periods
    np.testing.assert_allclose(times, t, atol=3e-3)


@pytest.mark.parametrize("zeta", ZETAS)
def test_mzv_is_klippers(zeta):
    """get_mzv_shaper(n=3, t=0.75): times [0, 0.375, 0.75] t_d, amplitudes placing zeros at
    r = 1 and 5/3 (least squares of its system), times K^i, K = exp(-0.75 zeta pi / df)."""
    T = np.array([0.0, 0.375, 0.75])
    M = [np.ones(3)]
    for r in (1.0, 5.0 / 3.0):
        M += [np.cos(2 * np.pi * r * T), np.sin(2 * np.pi * r * T)]
    A = np.linalg.lstsq(np.array(M), np.array([1.0, 0, 0, 0, 0]), rcond=None)[0]
    K = math.exp(-0.75 * zeta * math.pi / math.sqrt(1 - zeta**2))
    A = A * K ** np.arange(3)
    sh = get_shaper("mzv", zeta)
    np.testing.assert_allclose(sh.amplitudes, A / A.sum(), rtol=0, atol=1e-12)
    np.testing.assert_allclose(sh.phases / (2 * np.pi), T, rtol=0, atol=1e-15)
    # spaced 3/4 of the ZVD spacing (pi): three-quarters, not two-thirds
    assert math.isclose(sh.phases[1] / get_shaper("zvd", zeta).phases[1], 0.75, rel_tol=1e-15)
    assert residual(sh, 1.0, zeta) < 1e-12
    if zeta == 0.0:
        assert residual(sh, 5.0 / 3.0, 0.0) < 1e-12


def test_damped_ei_beyond_klippers_range_is_refused():
    assert get_shaper("ei", 0.4).amplitudes.size == 3 and get_shaper("2hump_ei", 0.3).amplitudes.size == 4
    for name, z in (("ei", 0.45), ("2hump_ei", 0.35)):
        with pytest.raises(InputError) as exc:
            get_shaper(name, z)
        assert exc.value.field == "damping_ratio"


# --- the default shaping space --------------------------------------------------------------

def test_default_space_is_task():
    from adeptsim.spec import load_case

    case = load_case("cases/optimize/adept_6kg.yaml", ["profile.shaper={type: zvd}"])
    assert case.profile.shaper.space == "task"


# --- the order of the modes with a time-varying frequency -----------------------------------

def oscillator_residuals(law, T, f_of_s, h=4e-6):
    """Residual amplitude after the motion of ``q'' + w_k(s(t))^2 q = s''(t)`` [1/s^2] for each
    mode ``k``, relative to its quasi-static deflection ``max|s''| / w_k(1)^2``: each step of
    ``h`` propagated exactly with its midpoint frequency and forcing, a node at every jump."""
    edges = np.concatenate([[0.0], np.asarray(law.breakpoints), [1.0]]) * T
    tt = [np.linspace(a, b, max(2, int(math.ceil((b - a) / h)) + 1)) for a, b in zip(edges[:-1], edges[1:])]
    tm = np.concatenate([0.5 * (t[1:] + t[:-1]) for t in tt])
    dt = np.concatenate([np.diff(t) for t in tt])
    s, _, s2, _ = law.evaluate(tm / T)
    f = s2 / T**2
    out = []
    for fk in f_of_s:
        w = 2 * np.pi * fk(s)
        c, sn, qs = np.cos(w * dt), np.sin(w * dt), f / w**2
        q = v = 0.0
        for i in range(dt.size):
            a = q - qs[i]
            q, v = qs[i] + a * c[i] + v / w[i] * sn[i], -a * w[i] * sn[i] + v * c[i]
        we = 2 * np.pi * float(fk(np.array([1.0]))[0])
        out.append(math.hypot(q, v / we) * we**2 / np.max(np.abs(f)))
    return np.array(out)


ORDER_CASES = {
    # f_1 constant, f_2 rising along the path: mode 2 first is the better
    "f1_const_f2_rising": (lambda s: 55.0 + 0 * s, lambda s: 60.0 + 40.0 * s),
    # f_1 constant, f_2 with a bump: mode 1 first is the better
    "f1_const_f2_bump": (lambda s: 40.0 + 0 * s, lambda s: 73.0 + 30.0 * np.sin(np.pi * s)),
}


@pytest.mark.parametrize("key", sorted(ORDER_CASES))
def test_two_mode_order_is_the_better(key):
    f_of_s = [lambda s, g=g: g(np.clip(s, 0.0, 1.0)) for g in ORDER_CASES[key]]
    freqs = lambda X: np.column_stack([g(X[:, 0]) for g in f_of_s])  # noqa: E731
    pos = lambda s: np.column_stack([np.asarray(s, float), np.zeros(np.size(s))])  # noqa: E731
    T, shapers = 0.3, [get_shaper("zv"), get_shaper("zv")]
    kw = dict(duration=T, fit="total", frequencies=freqs, position_of_s=pos)
    forced = {o: shape_law(BangBang(), shapers, order=o, **kw) for o in ((0, 1), (1, 0))}
    res = {o: oscillator_residuals(law, T, f_of_s) for o, law in forced.items()}
    worst = {o: float(r.max()) for o, r in res.items()}
    better = min(worst, key=worst.get)
    assert max(worst.values()) > 2.0 * min(worst.values()), worst  # the order matters here
    chosen = shape_law(BangBang(), shapers, **kw)
    assert chosen.mode_order == better, (worst, chosen.order_residuals)
    eta = np.linspace(0, 1, 501)
    np.testing.assert_array_equal(chosen.evaluate(eta)[0], forced[better].evaluate(eta)[0])
    # mode_residuals (WKB) agrees with the oscillators to a few %
    for o, law in forced.items():
        assert math.isclose(chosen.order_residuals[o], worst[o], rel_tol=0.1), (o, chosen.order_residuals, worst)


def test_constant_frequencies_keep_the_given_order():
    """Shifts commute: both orders give the same law, and the case's order is kept."""
    shapers = [get_shaper("zvd"), get_shaper("zv")]
    a = shape_law(Poly7(), shapers, duration=0.3, fit="total", frequencies=[45.0, 70.0])
    b = shape_law(Poly7(), shapers, duration=0.3, fit="total", frequencies=[45.0, 70.0], order=(1, 0))
    assert a.mode_order == (0, 1) and a.order_residuals == {}
    eta = np.linspace(0, 1, 1001)
    for x, y in zip(a.evaluate(eta), b.evaluate(eta)):
        np.testing.assert_allclose(x, y, atol=1e-10)
