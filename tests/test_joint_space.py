"""Joint-space study of thesis section 3.3 (Table 3.5, figures 3.11-3.16).

Trajectories are the default placement (docs/thesis_account.md): pick (-0.175, 0.325), lift 25 mm towards
the base, traverse 350 mm at y = 0.30, d = e = 25 mm, sampled at 20 kHz.  Joint values come
from the rigid IGM and kinematic model (eqs. 2.58-2.65, 2.80-2.85) via
:func:`adeptsim.kinematics.joint_trajectory`.

Spectral estimator (stated once, used for every spectral claim here): Welch, Hann,
nperseg = rate / 2 Hz = 10 000 samples (2 Hz resolution), 50 % overlap, mean removed
(:func:`adeptsim.spectral.psd` defaults), of the actuated joint accelerations
``qdd11, qdd21``.  Every record runs from -0.25 s to t_f_ref + 0.25 s (t_f_ref = 1 s) with the
robot at rest outside [0, t_f] (:func:`adeptsim.trajectory.evaluate_trajectory`): the half
segment of rest on each side makes the Hann/50 % overlap weights sum to a constant over the
whole motion (COLA), so the start and stop jumps of bang-bang and trapezoid accelerations are
weighted like the rest, and records of different t_f have the same length, the same segments
and the same normalisation.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest

from adeptsim import reference
from adeptsim.kinematics import check_reachable, joint_trajectory
from adeptsim.path import build_cycle
from adeptsim.profile import get_law
from adeptsim.robot import Robot
from adeptsim.spectral import band_energy, psd
from adeptsim.trajectory import evaluate_trajectory, sample_trajectory

ROBOT = Robot()
RATE = 20_000.0  # [Hz]
PAD = 0.25  # [s] rest before and after the motion (half a 2 Hz Welch segment)
RECORD = 1.0  # [s] motion window of every spectral record (the longest t_f used)
BLENDS = ("lame", "clothoid", "polar")
LAWS = {  # row order of Tables 3.4/3.5
    "poly7": ("poly7", {}),
    "bangbang": ("bangbang", {}),
    "trapezoid_1_4": ("trapezoid", {"accel_fraction": 0.25}),
    "trapezoid_1_8": ("trapezoid", {"accel_fraction": 0.125}),
}
HIGH = 50.0  # [Hz] "above 50 Hz" band: [50 Hz, Nyquist]


@lru_cache(maxsize=None)
def path(blend: str = "lame", d: float = 0.025):
    return build_cycle(pick=(-0.175, 0.325), lift=0.025, traverse=0.35, blend=blend, d=d, e=d)


def law(name: str):
    kind, params = LAWS[name]
    return get_law(kind, **params)


@lru_cache(maxsize=None)
def sampled(blend: str, law_name: str, t_f: float = 1.0):
    """Trajectory on [0, t_f] at RATE and its joint trajectory."""
    tr = sample_trajectory(path(blend), law(law_name), t_f, RATE)
    return tr, joint_trajectory(ROBOT, tr)


@lru_cache(maxsize=None)
def spectrum(blend: str = "lame", law_name: str = "poly7", t_f: float = 1.0, d: float = 0.025):
    """PSD of the actuated joint accelerations of a rest-padded record (module docstring)."""
    t = np.arange(int(round(-PAD * RATE)), int(round((RECORD + PAD) * RATE)) + 1) / RATE
    tr = evaluate_trajectory(path(blend, d), law(law_name), t_f, t)
    qdd = joint_trajectory(ROBOT, tr)["qdd"][:, [0, 2]]
    f, P, info = psd(qdd, RATE)
    assert info["resolution_hz"] == 2.0 and info["n_segments"] == 5
    return f, P


def high_energy(**kw) -> np.ndarray:
    f, P = spectrum(**kw)
    return band_energy(f, P, HIGH, RATE / 2)  # [(rad/s^2)^2] per actuated joint


COMBOS = [(b, name) for b in BLENDS for name in LAWS]


# ------------------------------------------------------------------ (1) reachability
@pytest.mark.parametrize("blend, law_name", COMBOS)
def test_placement_reachable_for_every_combination(blend, law_name):
    tr, js = sampled(blend, law_name)
    m = check_reachable(ROBOT, tr.t, tr.position)  # default margin 0.05 on both singularities
    # the default placement stays far from both singularities: min figures along the cycle
    assert m["serial"].min() > 0.78
    assert m["parallel"].min() > 0.9
    # at (0, 0.30); 0.6409 is the hand calculation transmission_by_hand of tests/test_kinematics.py
    assert m["transmission"].min() == pytest.approx(0.6409, abs=5e-4)
    assert np.abs(np.diff(js["q"], axis=0)).max() < 1e-3  # continuous (q11 crosses pi)


# ------------------------------------------------------------------ (2) Table 3.5
def table_3_5() -> tuple[np.ndarray, np.ndarray]:
    """Peak |qd| [rad/s] and |qdd| [rad/s^2] of the actuated joints, max over left/right,
    rows = laws (Table 3.5 order), columns = blends; sampled at 20 kHz on [0, t_f = 1 s]
    (jumps of the bang-bang/trapezoid accelerations are sampled on both sides)."""
    rate = np.empty((4, 3))
    accel = np.empty((4, 3))
    for j, blend in enumerate(BLENDS):
        for i, name in enumerate(LAWS):
            _, js = sampled(blend, name)
            rate[i, j] = np.abs(js["qd"][:, [0, 2]]).max()
            accel[i, j] = np.abs(js["qdd"][:, [0, 2]]).max()
    return rate, accel


def test_table_3_5_joint_peaks():
    rate, accel = table_3_5()
    assert np.all(np.isfinite(rate)) and np.all(np.isfinite(accel))
    assert np.all(rate > 0) and np.all(accel > 0)
    # Values computed here (t_f = 1 s), rows poly7, bang-bang, 1/4, 1/8 trapezoid,
    # columns Lame, clothoid, polar:
    #   rate  3.594 3.591 3.574 | 3.258 3.255 3.240 | 2.226 2.224 2.214 | 1.908 1.906 1.897
    #   accel 38.82 37.20 37.96 | 25.82 24.57 24.13 | 34.43 32.75 32.17 | 59.02 56.15 52.55
    # Table 3.5 prints 0.84 rad/s for poly7/Lame; docs/thesis_account.md: not reproducible with the
    # Table 2.2 geometry at any reachable placement (>= 1.38 rad/s).  Not tuned to it.
    ref = reference.load()["table_3_5"]
    thesis_rate, thesis_accel = np.array(ref["rate"]), np.array(ref["accel"])
    assert np.all(rate > 1.38) and np.all(rate > 1.5 * thesis_rate)

    # Ranking of the laws by peak joint rate follows their peak s' (35/16 > 2 > 4/3 > 8/7)
    # for every path: every law reaches its peak joint rate on the traverse, within 0.06 m
    # of its middle, where the joint-rate gain of the legs hardly varies (the peak joint
    # accelerations are reached in the corner blends).  The thesis's rate column
    # (trapezoids above poly7) does not hold physically.
    for j in range(3):
        assert list(np.argsort(-rate[:, j])) == [0, 1, 2, 3]
    assert not all(list(np.argsort(-thesis_rate[:, j])) == [0, 1, 2, 3] for j in range(3))
    # Ranking by peak joint acceleration: 1/8 trapezoid > poly7 > 1/4 trapezoid > bang-bang,
    # the same as the thesis's acceleration column, for every path.
    for j in range(3):
        assert list(np.argsort(-accel[:, j])) == [3, 0, 2, 1]
        assert list(np.argsort(-thesis_accel[:, j])) == [3, 0, 2, 1]
    # Longer path, higher peak joint rate (Lame 384.3 > clothoid 384.0 > polar 382.2 mm),
    # as in the thesis's rate columns.
    for i in range(4):
        assert rate[i, 0] > rate[i, 1] > rate[i, 2]
        assert thesis_rate[i, 0] > thesis_rate[i, 1] > thesis_rate[i, 2]


@pytest.mark.parametrize("law_name", ["poly7", "trapezoid_1_8"])
def test_joint_peaks_scale_with_cycle_time(law_name):
    """Same path, t_f halved: q(t) -> q(2t), so peak rates x2 and accelerations x4 exactly
    (up to the sample grid)."""
    _, js1 = sampled("lame", law_name, 1.0)
    _, js2 = sampled("lame", law_name, 0.5)
    # the 0.5 s grid is every other sample of the 1 s grid in eta
    np.testing.assert_allclose(js2["q"], js1["q"][::2], atol=1e-12)
    np.testing.assert_allclose(js2["qd"], 2 * js1["qd"][::2], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(js2["qdd"], 4 * js1["qdd"][::2], rtol=1e-9, atol=1e-7)


# ------------------------------------------------------------------ (3) spectral claims
def test_poly7_has_least_high_frequency_energy():
    """Section 3.3 / fig. 3.11: 'the spectral content of the 7th degree polynomial is much more
    forgiving than those of the trapezoidal and bang-bang profiles' (Lame path, t_f = 1 s)."""
    e_poly7 = high_energy(law_name="poly7")
    for other in ("bangbang", "trapezoid_1_4", "trapezoid_1_8"):
        e = high_energy(law_name=other)
        assert np.all(e_poly7 < 0.1 * e), other  # computed: 0.0070 vs 0.24, 0.22, 0.40


def test_halving_cycle_time_raises_psd_at_every_frequency():
    """Fig. 3.15 (t_f = 1, 0.5, 0.25 s): 'decreasing the cycle time inflates the energy content
    at all frequencies'.  Band 2-100 Hz (every Welch bin of the 2 Hz grid; the 0 Hz bin is
    the removed mean), same record length and resolution for every t_f."""
    f, P1 = spectrum(t_f=1.0)
    _, P2 = spectrum(t_f=0.5)
    _, P4 = spectrum(t_f=0.25)
    band = (f >= 1.0) & (f <= 100.0)
    assert band.sum() == 50
    assert np.all(P2[band] > P1[band])  # computed: ratio >= 4.0
    assert np.all(P4[band] > P2[band])  # computed: ratio >= 2.3


def test_sharper_corners_raise_high_frequency_energy():
    """Fig. 3.16 (symmetric blends d = e = 25, 12.5, 6.25 mm; the text prints 6.125):
    'the shorter the blending length ... the higher the energy content' (poly7, Lame)."""
    e = [high_energy(d=d) for d in (0.025, 0.0125, 0.00625)]
    assert np.all(e[1] > e[0]) and np.all(e[2] > e[1])  # computed: 0.0070, 0.085, 4.5


def test_path_ranking_of_high_frequency_energy():
    """Fig. 3.14 (poly7): 'Lame curves correspond to trajectories with lower energy while polar
    polynomials correspond to higher energies'.  Holds above 50 Hz (computed 0.0070, 0.0113,
    0.0254); over the whole band the order is the reverse (the longer Lame path needs larger
    accelerations: 74.4, 72.9, 66.3), so the claim is about the high-frequency content."""
    e = [high_energy(blend=b) for b in BLENDS]
    assert np.all(e[0] < e[1]) and np.all(e[1] < e[2])
    total = [band_energy(*spectrum(blend=b), 0.0, RATE / 2) for b in BLENDS]
    assert np.all(total[0] > total[1]) and np.all(total[1] > total[2])
