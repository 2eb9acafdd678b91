"""Input shapers (issue 10): impulse sequences against their closed forms, the shaped law's
exactness, the time-varying phase, and the sampled trajectory carrying it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adeptsim.errors import InputError
from adeptsim.profile import SHAPERS, BangBang, Poly7, Trapezoid, get_shaper, sensitivity, shape_law
from adeptsim.profile.shaped import Phase
from adeptsim.profile.shapers import V_TOL
from adeptsim.trajectory import sample_trajectory
from adeptsim.path import build_cycle


def test_registry_has_the_standard_set():
    assert set(SHAPERS) == {"zv", "zvd", "mzv", "ei", "2hump_ei"}
    with pytest.raises(InputError) as exc:
        get_shaper("zvdd")
    assert exc.value.field == "shaper"


@pytest.mark.parametrize("name", ["zv", "zvd", "mzv", "ei", "2hump_ei"])
@pytest.mark.parametrize("zeta", [0.0, 0.05])
def test_unit_gain_and_design_point(name, zeta):
    sh = get_shaper(name, zeta)
    assert math.isclose(sh.amplitudes.sum(), 1.0) and np.all(sh.amplitudes > 0)
    v = float(sensitivity(sh, 1.0, zeta)[0])
    if name == "ei":  # EI leaves V_tol at the design point (exactly, damped too: tests/test_shaper_designs.py)
        assert abs(v - V_TOL) < 1e-10
    else:
        assert v < 1e-10


def test_zv_closed_form_and_insensitivity_order():
    r = np.linspace(0.7, 1.3, 61)
    np.testing.assert_allclose(sensitivity(get_shaper("zv"), r), np.abs(np.cos(np.pi * r / 2)), atol=1e-12)
    np.testing.assert_allclose(sensitivity(get_shaper("zvd"), r), np.cos(np.pi * r / 2) ** 2, atol=1e-12)
    # EI: below V_tol over [0.8, 1.2] (Singhose's 5 % band); 2-hump EI over a wider one
    band = (r >= 0.8) & (r <= 1.2)
    assert np.max(sensitivity(get_shaper("ei"), r[band])) <= V_TOL + 1e-9
    wide = (r >= 0.7) & (r <= 1.3)
    assert np.max(sensitivity(get_shaper("2hump_ei"), r[wide])) <= V_TOL + 1e-6


def test_durations():
    f = 50.0
    assert math.isclose(get_shaper("zv").duration(f), 0.5 / f)
    assert math.isclose(get_shaper("zvd").duration(f), 1.0 / f)
    assert math.isclose(get_shaper("mzv").duration(f), 0.75 / f)
    assert math.isclose(get_shaper("2hump_ei").duration(f), 1.5 / f)
    assert math.isclose(get_shaper("zv", 0.1).duration(f), 0.5 / (f * math.sqrt(1 - 0.01)))


def test_constant_frequency_is_the_convolution():
    """s(t) = sum A_i s_b(t - t_i), the total duration kept and the base law shortened."""
    T, f = 0.4, 40.0
    law = shape_law(BangBang(), [get_shaper("zvd")], duration=T, fit="total", frequencies=[f])
    D = 1.0 / f
    assert math.isclose(law.total, T) and math.isclose(law.base_duration, T - D, rel_tol=1e-12)
    assert math.isclose(law.shaper_duration, D, rel_tol=1e-9)
    t = np.linspace(-0.01, T + 0.01, 2001)
    Tb = T - D
    ref = sum(a * BangBang().evaluate((t - ti) / Tb)[0] for a, ti in zip([0.25, 0.5, 0.25], [0, D / 2, D]))
    np.testing.assert_allclose(law.evaluate(t / T)[0], ref, atol=1e-13)
    # breakpoints: 3 copies x jumps at 0, T_b/2, T_b, minus the start and the end
    expect = np.sort(np.concatenate([np.array([0, Tb / 2, Tb]) + ti for ti in (0, D / 2, D)]))[1:-1] / T
    np.testing.assert_allclose(law.breakpoints, expect, atol=1e-12)


def test_two_modes_convolve():
    law = shape_law(Poly7(), [get_shaper("zv"), get_shaper("zv")], duration=0.3, fit="total", frequencies=[50, 80])
    assert math.isclose(law.shaper_duration, 0.5 / 50 + 0.5 / 80, rel_tol=1e-9)
    assert len(law.copies) == 4 and math.isclose(sum(a for a, _ in law.copies), 1.0)


def test_derivatives_are_consistent():
    """s', s'', s''' of a shaped law with a varying frequency against central differences."""
    phase_f = lambda X: np.column_stack([40 + 300 * X[:, 0] ** 2])  # noqa: E731  (a frequency that varies)
    path = build_cycle()
    pos = lambda s: path.evaluate(np.clip(s, 0, 1) * path.length)[0]  # noqa: E731
    law = shape_law(Poly7(), [get_shaper("zvd")], duration=0.3, fit="total", frequencies=phase_f, position_of_s=pos)
    eta = np.linspace(0.05, 0.95, 37)
    h = 1e-6
    for k in range(3):
        num = (law.evaluate(eta + h)[k] - law.evaluate(eta - h)[k]) / (2 * h)
        np.testing.assert_allclose(law.evaluate(eta)[k + 1], num, rtol=2e-5, atol=2e-5 * (k + 1) * 10 ** k)


def test_time_varying_phase_lag():
    """Copy i lags by the phase theta_i of the local frequency: phi(t) - phi(u_i(t)) = theta_i."""
    t = np.linspace(0, 0.3, 31)
    ph = Phase(t, 2 * np.pi * (50 + 30 * np.sin(10 * t)))
    tt = np.linspace(0.0, 0.35, 200)
    u, u1, _, _ = ph.warp(tt, np.pi)
    np.testing.assert_allclose(ph.phi(tt) - ph.phi(u), np.pi, atol=1e-10)
    np.testing.assert_allclose(ph.unwarp(u, np.pi), tt, atol=1e-12)
    np.testing.assert_allclose(u1, ph.omega(tt) / ph.omega(u), rtol=1e-12)


def test_sampled_trajectory_carries_the_shaped_law_with_jumps_at_nodes():
    path = build_cycle()
    law = shape_law(Trapezoid(0.125), [get_shaper("zv")], duration=0.3, fit="total", frequencies=[57.3])
    tr = sample_trajectory(path, law, 0.3, 20000.0)
    jumps = law.breakpoints * 0.3
    assert np.all(np.min(np.abs(tr.t[:, None] - jumps[None, :]), axis=0) < 1e-15)  # every jump is a node
    assert tr.t[-1] == 0.3 and np.all(np.diff(tr.t) > 0)
    s, s1, s2, _ = law.evaluate(tr.t / 0.3)
    np.testing.assert_allclose(tr.sigma, path.length * s, atol=1e-15)
    np.testing.assert_allclose(tr.sigma_ddot, path.length * s2 / 0.09, rtol=1e-12, atol=1e-12)
    # at a jump node the sample is the left limit (the piece before it)
    k = int(np.argmin(np.abs(tr.t - jumps[0])))
    left = law.evaluate([jumps[0] / 0.3], piece=0)[2][0]
    assert math.isclose(tr.sigma_ddot[k], path.length * left / 0.09, rel_tol=1e-9)


def test_shaper_longer_than_the_cycle_is_refused():
    with pytest.raises(InputError) as exc:
        shape_law(Poly7(), [get_shaper("2hump_ei")], duration=0.05, fit="total", frequencies=[10.0])
    assert exc.value.field == "shapers"


@pytest.mark.parametrize("base", [Poly7(), Trapezoid(0.25)])
def test_convolution_of_a_smooth_law_holds_at_rest_ends(base):
    """Copies that have finished (or not started) are at rest, not the continued polynomial."""
    T, f = 0.3, 45.0
    law = shape_law(base, [get_shaper("zvd"), get_shaper("zv")], duration=T, fit="total", frequencies=[f, 70.0])
    t = np.linspace(0.0, T, 3001)
    Tb = law.base_duration
    d1, d2 = 1.0 / (2 * f), 1.0 / 140.0
    ref = np.zeros_like(t)
    for a, ti in zip([0.25, 0.5, 0.25], [0, d1, 2 * d1]):
        for b, tj in zip([0.5, 0.5], [0, d2]):
            ref += a * b * base.evaluate((t - ti - tj) / Tb)[0]
    s, s1, _, _ = law.evaluate(t / T)
    np.testing.assert_allclose(s, ref, atol=1e-12)
    assert s[-1] == 1.0 and s1[-1] == 0.0


def test_sampled_peaks_agree_with_the_exact_peaks_of_an_analytic_law():
    """sampled_peaks (used for shaped laws) against trajectory_peaks (roots of the pieces)."""
    from adeptsim.trajectory import sampled_peaks, trajectory_peaks

    path = build_cycle()
    for law in (BangBang(), Trapezoid(0.125), Poly7()):
        tr = sample_trajectory(path, law, 0.43, 20000.0)
        exact, approx = trajectory_peaks(path, law, 0.43), sampled_peaks(path, law, 0.43, tr)
        assert approx.max_speed == pytest.approx(exact.max_speed, rel=1e-6)
        assert approx.max_accel == pytest.approx(exact.max_accel, rel=1e-4)
