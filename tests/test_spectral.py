"""Spectral estimates used for section 3.3 (figures 3.11-3.16)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adeptsim.errors import InputError
from adeptsim.spectral import DEFAULT_RESOLUTION_HZ, band_energy, psd

RATE = 20_000.0


def sine(amp, freq, duration=1.0, rate=RATE, phase=0.3, offset=0.0):
    t = np.arange(int(round(duration * rate))) / rate
    return t, offset + amp * np.sin(2 * np.pi * freq * t + phase)


@settings(max_examples=30, derandomize=True, deadline=None)
@given(amp=st.floats(0.1, 50.0), freq=st.floats(20.0, 2000.0), offset=st.floats(-10, 10))
def test_sine_peak_and_parseval(amp, freq, offset):
    _, x = sine(amp, freq, offset=offset)
    f, P, info = psd(x, RATE)
    # peak at the sine's frequency, within one bin
    assert abs(f[np.argmax(P)] - freq) <= info["bin_hz"]
    # Parseval: total power = variance = amp^2 / 2 (the mean is removed)
    total = band_energy(f, P, 0.0, RATE / 2)
    assert total == pytest.approx(amp**2 / 2, rel=0.02)
    # nearly all of it within a few bins of the line (Hann main lobe is +/- 2 bins)
    near = band_energy(f, P, freq - 3 * info["bin_hz"], freq + 3 * info["bin_hz"])
    assert near > 0.98 * total


def test_default_settings_for_one_second():
    _, x = sine(1.0, 100.0)
    f, P, info = psd(x, RATE)
    assert info == {
        "window": "hann", "nperseg": 10_000, "noverlap": 5_000, "nfft": 10_000,
        "detrend": "constant", "resolution_hz": 2.0, "bin_hz": 2.0, "n_segments": 3,
    }
    assert DEFAULT_RESOLUTION_HZ == 2.0
    assert f[0] == 0 and f[-1] == RATE / 2 and P.shape == f.shape


def test_short_signal_is_zero_padded_not_truncated_resolution():
    _, x = sine(1.0, 100.0, duration=0.25)
    f, P, info = psd(x, RATE, resolution_hz=1.0)
    assert info["nperseg"] == 5_000 and info["nfft"] == 20_000
    assert info["resolution_hz"] == 4.0 and info["bin_hz"] == 1.0
    assert band_energy(f, P, 0, RATE / 2) == pytest.approx(0.5, rel=0.05)


def test_white_noise_level_and_columns():
    rng = np.random.default_rng(3)
    sigma = np.array([1.0, 3.0])
    x = rng.standard_normal((40_000, 2)) * sigma
    f, P, info = psd(x, RATE, resolution_hz=20.0)
    assert P.shape == (f.size, 2)
    # one-sided white density = sigma^2 / (rate / 2)
    np.testing.assert_allclose(np.median(P[1:-1], axis=0), sigma**2 / (RATE / 2), rtol=0.1)
    np.testing.assert_allclose(band_energy(f, P, 0, RATE / 2), sigma**2, rtol=0.03)
    np.testing.assert_allclose(psd(x[:, 1], RATE, resolution_hz=20.0)[1], P[:, 1])


def test_band_energy_additive_and_trapezoid():
    f = np.linspace(0, 100, 51)
    P = np.column_stack([np.ones_like(f), f])
    whole = band_energy(f, P, 0, 100)
    np.testing.assert_allclose(whole, [100.0, 5000.0])
    parts = band_energy(f, P, 0, 13.3) + band_energy(f, P, 13.3, 57.1) + band_energy(f, P, 57.1, 100)
    np.testing.assert_allclose(parts, whole, rtol=1e-12)
    # linear P is integrated exactly between arbitrary edges
    np.testing.assert_allclose(band_energy(f, P[:, 1], 10.5, 20.5), (20.5**2 - 10.5**2) / 2)
    assert isinstance(band_energy(f, P[:, 0], 0, 1), float)
    assert band_energy(f, P[:, 0], 200, 300) == 0.0  # clipped to the estimated range
    assert band_energy(f, P[:, 0], -5, 1000) == pytest.approx(100.0)


def test_bad_inputs():
    with pytest.raises(InputError):
        psd(np.zeros(4), RATE)
    with pytest.raises(InputError):
        psd(np.zeros(100), -1.0)
    with pytest.raises(InputError):
        psd(np.full(100, np.nan), RATE)
    with pytest.raises(InputError):
        psd(np.zeros(100), RATE, resolution_hz=0)
    with pytest.raises(InputError):
        band_energy(np.arange(3.0), np.zeros(3), 2, 1)


# --- the numpy estimator and peak search against scipy.signal (an independent implementation)
@pytest.mark.parametrize("n,nperseg,nfft,k", [(1000, 400, 400, 3), (300, 300, 1000, 2), (1001, 333, 333, 1),
                                              (5000, 1000, 1001, 1)])
def test_welch_equals_scipy_signal_welch(n, nperseg, nfft, k):
    import scipy.signal

    from adeptsim.spectral import welch

    x = np.random.default_rng(n).standard_normal((n, k)) + 3.0
    f, P = welch(x, 2000.0, nperseg, nperseg // 2, nfft)
    f2, P2 = scipy.signal.welch(x, fs=2000.0, window="hann", nperseg=nperseg, noverlap=nperseg // 2, nfft=nfft,
                                detrend="constant", return_onesided=True, scaling="density", axis=0,
                                average="mean")
    assert np.array_equal(f, f2)
    assert np.max(np.abs(P - P2)) <= 1e-12 * np.max(P2)


def test_find_peaks_equals_scipy_signal_find_peaks_with_prominence():
    import scipy.signal

    from adeptsim.spectral import find_peaks

    rng = np.random.default_rng(7)
    for _ in range(300):
        x = np.round(rng.standard_normal(60) * 3.0)       # integer values: plateaus and ties
        for prom in (0.0, 0.5, 2.0, 5.0):
            assert np.array_equal(find_peaks(x, prom), scipy.signal.find_peaks(x, prominence=prom)[0])
