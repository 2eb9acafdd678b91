"""Tests of the task-space trajectory (section 3.3): Table 3.4, exact peaks, finite differences."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.special import fresnel

from adeptsim.errors import InputError
from adeptsim.path import build_cycle
from adeptsim.profile import get_law
from adeptsim.reference import load
from adeptsim.trajectory import evaluate_trajectory, sample_trajectory, trajectory_peaks

SEEDED = settings(derandomize=True, max_examples=15, deadline=None,
                  suppress_health_check=[HealthCheck.too_slow])

# Table 3.4 layout (thesis_reference.yaml): rows = profiles, columns = paths
PROFILES = [("poly7", {}), ("bangbang", {}), ("trapezoid", {"accel_fraction": 0.25}),
            ("trapezoid", {"accel_fraction": 0.125})]
PATHS = ["lame", "clothoid", "polar"]


def chapter3_path(blend: str):
    """The chapter-3 cycle: pick (-0.175, 0.325), h = 25 mm, L = 350 mm, d = e = 25 mm, m = 3."""
    return build_cycle(pick=(-0.175, 0.325), lift=0.025, traverse=0.35, blend=blend, d=0.025, e=0.025, degree=3.0)


def table_speed_accel(path, law, t_f=1.0):
    """Table 3.4's definitions (docs/thesis_account.md): speed = s' L_total, acceleration =
    sqrt((s'' L)^2 + (kappa (s' L)^2)^2), maximised exactly."""
    p = trajectory_peaks(path, law, t_f)
    return p.max_speed, p.max_accel


# ---- reference values: Table 3.4 ---------------------------------------------------------------

@pytest.mark.parametrize("row", range(4), ids=[f"{n}{p.get('accel_fraction', '')}" for n, p in PROFILES])
@pytest.mark.parametrize("col", [0, 2], ids=["lame", "polar"])
def test_table_3_4_lame_and_polar(row, col):
    # Table 3.4, t_f = 1 s.  Lamé and polar entries within 0.5 %; polar with the 1/8 trapezoid
    # within 1.5 % (1.05 % here: the peak is the one-sided limit at eta = 1/8, docs/thesis_account.md ~1 %).
    ref = load()["table_3_4"]
    name, params = PROFILES[row]
    speed, accel = table_speed_accel(chapter3_path(PATHS[col]), get_law(name, **params))
    tol_a = 0.015 if (row, col) == (3, 2) else 0.005
    assert speed == pytest.approx(ref["speed"][row][col], rel=0.005)
    assert accel == pytest.approx(ref["accel"][row][col], rel=tol_a)


# Clothoid column of Table 3.4 (t_f = 1 s), project value vs thesis (deviation):
#   profile          speed [m/s]                    accel [m/s^2]
#   poly7            0.83999 vs 0.83347 (+0.78 %)   7.4814 vs 7.3686  (+1.53 %)
#   bang-bang        0.76799 vs 0.76095 (+0.93 %)   5.0640 vs 4.7268  (+7.13 %)
#   1/4 trapezoid    0.51199 vs 0.50802 (+0.78 %)   6.7520 vs 6.2916  (+7.32 %)
#   1/8 trapezoid    0.43885 vs 0.43545 (+0.78 %)   11.5748 vs 10.7638 (+7.53 %)
# The thesis speeds imply L_total = 0.83347 / 2.1875 = 0.38102 m, i.e. a 40.51 mm blend: neither
# the 41.333 mm of Table 3.1 nor the 41.998 mm of the exact symmetric clothoid pair (which the
# totals of Tables 4.3 and 4.12 need).  The column is not reproduced; the project reports its own.
# Speeds, closed form: s'_max L_total / t_f with the peak rates 35/16, 2, 4/3, 8/7 of the laws
# (eqs. 3.20-3.28, tests/test_profile.py) and L_total = 0.4 - 4 x 25 mm + 2 sqrt(2) a / (C + S)
# (eq. 3.4 with a = 25 mm; the Fresnel integrals of eq. 3.2 at pi/4 are scipy's at sqrt(1/2)).
_S, _C = fresnel(math.sqrt(0.5))
CLOTHOID_L_TOTAL = 0.4 - 4 * 0.025 + 2 * math.sqrt(2) * 0.025 / (_C + _S)
CLOTHOID_SPEED = [r * CLOTHOID_L_TOTAL / 1.0 for r in (35 / 16, 2.0, 4 / 3, 8 / 7)]  # t_f = 1 s
# REGRESSION VALUE: the accelerations are adeptsim's own output at commit b943c1f, not an
# independent reference (the peak of |T s'' L + kappa N (s' L)^2| along the clothoid has no
# closed form here; the thesis column is not reproduced, see above).
CLOTHOID_PROJECT_ACCEL = [7.4814, 5.0640, 6.7520, 11.5748]


@pytest.mark.parametrize("row", range(4), ids=[f"{n}{p.get('accel_fraction', '')}" for n, p in PROFILES])
def test_table_3_4_clothoid_column_is_computed(row):
    """Speed against its closed form; acceleration a REGRESSION VALUE (adeptsim's own output)."""
    ref = load()["table_3_4"]
    name, params = PROFILES[row]
    path = chapter3_path("clothoid")
    speed, accel = table_speed_accel(path, get_law(name, **params))
    assert np.isfinite(speed) and np.isfinite(accel)
    assert speed == pytest.approx(CLOTHOID_SPEED[row], abs=1e-5)  # closed form (above)
    assert accel == pytest.approx(CLOTHOID_PROJECT_ACCEL[row], abs=1e-4)  # REGRESSION VALUE (above)
    # the speed ratio to the thesis is the path-length ratio (speed = s'_max L_total); the
    # thesis's bang-bang speeds are all ~0.14 % low (its sampled peak misses eta = 1/2)
    if name != "bangbang":
        implied_length = ref["speed"][row][1] / get_law(name, **params).peak_rate()[1]
        assert implied_length == pytest.approx(0.38102, abs=3e-5)


# ---- peaks -------------------------------------------------------------------------------------

def test_peak_speed_is_analytic():
    path = chapter3_path("lame")
    p = trajectory_peaks(path, get_law("poly7"), 0.3)
    assert p.max_speed == pytest.approx(35 / 16 * path.length / 0.3, rel=1e-14)
    assert p.t_max_speed == pytest.approx(0.15, abs=1e-14)
    q = trajectory_peaks(path, get_law("trapezoid", accel_fraction=0.2), 0.5)
    assert q.max_speed == pytest.approx(path.length / 0.8 / 0.5, rel=1e-14) and q.t_max_speed == pytest.approx(0.1)


@pytest.mark.parametrize("blend", PATHS)
@pytest.mark.parametrize("law", [("poly7", {}), ("bangbang", {}), ("trapezoid", {"accel_fraction": 0.125})])
def test_peaks_bound_and_match_dense_samples(blend, law):
    path = chapter3_path(blend)
    lw = get_law(law[0], **law[1])
    t_f = 0.3
    p = trajectory_peaks(path, lw, t_f)
    tr = sample_trajectory(path, lw, t_f, 200_000.0)
    assert np.max(tr.speed) <= p.max_speed * (1 + 1e-12)
    assert np.max(tr.accel_norm) <= p.max_accel * (1 + 1e-9)
    assert np.max(tr.speed) == pytest.approx(p.max_speed, rel=1e-6)
    assert np.max(tr.accel_norm) == pytest.approx(p.max_accel, rel=1e-4)
    # the time of the acceleration peak: the trajectory reaches the peak there
    near = evaluate_trajectory(path, lw, t_f, p.t_max_accel + np.array([-1e-9, 0.0, 1e-9]))
    assert np.max(near.accel_norm) == pytest.approx(p.max_accel, rel=1e-6)


def test_peaks_scale_with_cycle_time():
    path = chapter3_path("polar")
    lw = get_law("poly7")
    a, b = trajectory_peaks(path, lw, 1.0), trajectory_peaks(path, lw, 0.25)
    assert b.max_speed == pytest.approx(4 * a.max_speed, rel=1e-13)
    assert b.max_accel == pytest.approx(16 * a.max_accel, rel=1e-9)
    assert b.t_max_accel == pytest.approx(a.t_max_accel / 4, rel=1e-6)


def test_peaks_symmetric_corners_report_earliest():
    p = trajectory_peaks(chapter3_path("lame"), get_law("poly7"), 1.0)
    assert p.t_max_accel < 0.5


# ---- sampled trajectory -----------------------------------------------------------------------

def test_sampling_grid_and_end_states():
    path = chapter3_path("lame")
    tr = sample_trajectory(path, get_law("poly7"), 0.3, 20_000.0)
    assert tr.t.shape == (6001,) and tr.t[0] == 0.0 and tr.t[-1] == pytest.approx(0.3, abs=1e-15)
    np.testing.assert_allclose(np.diff(tr.t), 1 / 20_000.0, rtol=1e-9)
    for name in ("position", "velocity", "acceleration"):
        assert getattr(tr, name).shape == (6001, 2)
    np.testing.assert_allclose(tr.position[[0, -1]], [path.pick, path.end_point], atol=1e-13)
    np.testing.assert_allclose(tr.velocity[[0, -1]], 0.0, atol=1e-12)
    np.testing.assert_allclose(tr.acceleration[[0, -1]], 0.0, atol=1e-9)
    np.testing.assert_allclose(tr.sigma[-1], path.length, rtol=1e-15)


def test_acceleration_decomposition():
    path = chapter3_path("clothoid")
    tr = sample_trajectory(path, get_law("bangbang"), 0.5, 4000.0)
    _, tangent, kappa = path.evaluate(tr.sigma)
    normal = np.column_stack([-tangent[:, 1], tangent[:, 0]])
    np.testing.assert_allclose(np.sum(tr.acceleration * tangent, axis=1), tr.sigma_ddot, atol=1e-12)
    np.testing.assert_allclose(np.sum(tr.acceleration * normal, axis=1), kappa * tr.sigma_dot**2, atol=1e-12)
    np.testing.assert_allclose(tr.accel_norm, np.linalg.norm(tr.acceleration, axis=1), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(tr.speed, np.linalg.norm(tr.velocity, axis=1), rtol=1e-12, atol=1e-15)


@st.composite
def cases(draw):
    blend = draw(st.sampled_from(PATHS))
    d = draw(st.floats(0.01, 0.025))
    e = d if blend == "polar" else draw(st.floats(0.6, 1.6)) * d
    path = build_cycle(pick=(-0.175, 0.325), lift=0.025, traverse=0.35, blend=blend, d=d, e=e)
    name = draw(st.sampled_from(["poly7", "bangbang", "trapezoid"]))
    params = {"accel_fraction": draw(st.floats(0.05, 0.5))} if name == "trapezoid" else {}
    t_f = draw(st.floats(0.25, 1.0))
    return path, get_law(name, **params), t_f


@settings(SEEDED, max_examples=8)  # each example samples at 200 kHz; 8 derandomised examples
@given(cases())
def test_finite_differences_match_analytic(case):
    path, law, t_f = case
    rate = 200_000.0  # central-difference truncation error ~ dt^2 (checked: it falls 4x per halving)
    tr = sample_trajectory(path, law, t_f, rate)
    dt = 1.0 / rate
    # times of every discontinuity of s'' or of the curvature's derivative
    from adeptsim.trajectory import _eta_of_sigma

    cuts = [0.0, 1.0, *law.breakpoints, *_eta_of_sigma(law, path.length, path.breakpoints[1:-1])]
    cuts = np.array(cuts) * t_f
    i = np.arange(1, tr.t.size - 1)
    far = np.min(np.abs(tr.t[i, None] - cuts[None, :]), axis=1) > 2.5 * dt
    i = i[far]
    v_fd = (tr.position[i + 1] - tr.position[i - 1]) / (2 * dt)
    a_fd = (tr.velocity[i + 1] - tr.velocity[i - 1]) / (2 * dt)
    vmax, amax = np.max(tr.speed), np.max(tr.accel_norm)
    np.testing.assert_allclose(v_fd, tr.velocity[i], atol=1e-5 * vmax)
    np.testing.assert_allclose(a_fd, tr.acceleration[i], atol=1e-4 * amax)


# ---- bad inputs --------------------------------------------------------------------------------

@pytest.mark.parametrize("t_f", [0.0, -1.0, float("nan"), float("inf"), "fast"])
def test_bad_cycle_time(t_f):
    path, law = chapter3_path("lame"), get_law("poly7")
    for call in (lambda: sample_trajectory(path, law, t_f, 1000.0), lambda: trajectory_peaks(path, law, t_f)):
        with pytest.raises(InputError) as exc:
            call()
        assert exc.value.field == "cycle_time"


@pytest.mark.parametrize("rate", [0.0, -10.0, float("nan"), 1.0])
def test_bad_rate(rate):
    with pytest.raises(InputError) as exc:
        sample_trajectory(chapter3_path("lame"), get_law("poly7"), 0.3, rate)
    assert exc.value.field == "rate"
