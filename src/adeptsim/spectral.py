"""Power spectral densities of sampled signals (section 3.3, figures 3.11-3.16 of the thesis).

The thesis compares motion laws and blends by the frequency content of the joint
accelerations ("the energy at high frequency excites the vibration modes").  It shows the
spectra but does not state its estimator, so the choice is made here and written down:

* Welch's method along axis 0 (time), Hann window, 50 % overlap,
  one-sided density scaling ([unit^2/Hz]), mean removed per segment (``detrend='constant'``)
  so that the static part of a signal does not leak into the low bins.
* Default segment length: the frequency resolution ``rate / nperseg`` is 2 Hz
  (``DEFAULT_RESOLUTION_HZ``) but a segment is never longer than the signal.  For a 1 s
  signal this gives three half-overlapping segments of 0.5 s (averaging lowers the variance
  of the estimate); for a signal of 0.5 s or shorter a single segment of the whole signal.
* When the requested resolution needs a segment longer than the signal, the segment is the
  whole signal and it is zero-padded (``nfft``) to the requested bin spacing.  Zero padding
  interpolates the spectrum; it does not add resolution: ``info['resolution_hz']`` is always
  the true ``rate / nperseg`` and ``info['bin_hz']`` the bin spacing ``rate / nfft``.

Parseval: with these settings ``sum(P) * bin_hz`` (or :func:`band_energy` over all
frequencies) equals the mean-removed signal's variance for a stationary signal, up to the
window's loss at the segment ends.

The estimator and the peak search are written here in numpy (:func:`welch`,
:func:`find_peaks`, the same definitions as ``scipy.signal.welch`` and
``scipy.signal.find_peaks``, checked against them in ``tests/test_spectral.py``): importing
``scipy.signal`` takes seconds with scipy 1.17, longer than a whole simulation.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from adeptsim.errors import InputError

__all__ = ["psd", "welch", "find_peaks", "band_energy", "DEFAULT_RESOLUTION_HZ"]

#: Default frequency resolution of :func:`psd` [Hz].
DEFAULT_RESOLUTION_HZ = 2.0


def welch(x: np.ndarray, rate: float, nperseg: int, noverlap: int, nfft: int) -> tuple[np.ndarray, np.ndarray]:
    """Welch's averaged periodogram along axis 0: periodic Hann window, each segment's mean
    removed, one-sided density scaling ``2 |X_k|^2 / (rate sum w^2)`` (DC and, for even
    ``nfft``, Nyquist not doubled), mean over the segments that fit (no padding); the
    definitions of ``scipy.signal.welch(..., window="hann", detrend="constant",
    scaling="density", average="mean")``.  ``x`` is ``(n,)`` or ``(n, k)``; returns
    ``f (nfft // 2 + 1,)`` [Hz] and ``P`` of the shape of ``x`` with time replaced by frequency.
    """
    arr = np.asarray(x, dtype=float)
    step = nperseg - noverlap
    w = 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(nperseg) / nperseg)
    xt = np.ascontiguousarray(np.moveaxis(arr, 0, -1))                              # ([k,] n)
    segs = np.lib.stride_tricks.sliding_window_view(xt, nperseg, axis=-1)[..., ::step, :]   # ([k,] s, nperseg)
    segs = (segs - segs.mean(axis=-1, keepdims=True)) * w
    X = np.fft.rfft(segs, n=nfft, axis=-1)
    P = (X.real ** 2 + X.imag ** 2).mean(axis=-2) / (rate * float(w @ w))
    P[..., 1:(nfft + 1) // 2] *= 2.0   # one-sided: every bin but DC and the Nyquist bin of an even nfft
    return np.fft.rfftfreq(nfft, 1.0 / rate), np.moveaxis(P, -1, 0)


def find_peaks(x: np.ndarray, prominence: float = 0.0) -> np.ndarray:
    """Indices of the local maxima of ``x`` ``(n,)`` whose prominence is at least ``prominence``.

    A maximum is a sample higher than its left neighbour and not lower than the samples up to
    the next lower one (a flat top counts once, at its middle, rounded down); its prominence is
    its height above the higher of the two lowest points between it and the nearest higher
    sample (or the end) on either side: the definitions of ``scipy.signal.find_peaks`` and
    ``scipy.signal.peak_prominences`` (no window).  Ascending order.
    """
    a = np.asarray(x, dtype=float)
    n = a.size
    if n < 3:
        return np.array([], dtype=int)
    # a prominence never exceeds the height above the lowest sample: skip the rest unexamined
    rise = np.flatnonzero((a[1:-1] > a[:-2]) & (a[1:-1] - a.min() >= prominence)) + 1
    peaks = []
    for i in rise:
        j = i + 1
        while j < n - 1 and a[j] == a[i]:
            j += 1
        if a[j] < a[i]:
            peaks.append((i + j - 1) // 2)
    out = []
    for p in peaks:
        higher = np.flatnonzero(a[:p] > a[p])
        left = a[(higher[-1] + 1 if higher.size else 0):p + 1].min()
        higher = np.flatnonzero(a[p + 1:] > a[p])
        right = a[p:(p + 1 + higher[0] if higher.size else n)].min()
        if a[p] - max(left, right) >= prominence:
            out.append(p)
    return np.asarray(out, dtype=int)


def psd(x: Any, rate: float, resolution_hz: float | None = None) -> tuple[np.ndarray, np.ndarray, dict]:
    """One-sided power spectral density by Welch's method (see the module docstring).

    Parameters
    ----------
    x:
        Signal, ``(n,)`` or ``(n, k)`` (k channels, time along axis 0), any unit ``u``.
    rate:
        Sampling rate [Hz].
    resolution_hz:
        Wanted frequency resolution ``rate / nperseg`` [Hz]; ``None`` means
        ``DEFAULT_RESOLUTION_HZ`` (2 Hz).  Use the same value to compare spectra of signals
        of different duration.

    Returns
    -------
    f : ``(m,)`` [Hz]
    P : ``(m,)`` or ``(m, k)`` [u^2/Hz]
    info : dict with ``window='hann'``, ``nperseg``, ``noverlap``, ``nfft``, ``detrend``,
        ``resolution_hz`` (``rate / nperseg``), ``bin_hz`` (``rate / nfft``) and
        ``n_segments``.

    Raises
    ------
    InputError
        For a non-positive rate or resolution, fewer than 8 samples or non-finite values.
    """
    arr = np.asarray(x, dtype=float)
    if arr.ndim not in (1, 2):
        raise InputError("signal", f"expected shape (n,) or (n, k), got {arr.shape}")
    n = arr.shape[0]
    if n < 8:
        raise InputError("signal", f"needs at least 8 samples, got {n}")
    if not np.all(np.isfinite(arr)):
        raise InputError("signal", "contains nan or inf")
    if not (rate > 0 and math.isfinite(rate)):
        raise InputError("rate", f"must be a positive number of Hz, got {rate}")
    res = DEFAULT_RESOLUTION_HZ if resolution_hz is None else float(resolution_hz)
    if not (res > 0 and math.isfinite(res)):
        raise InputError("resolution_hz", f"must be positive, got {resolution_hz}")
    wanted = max(int(round(rate / res)), 8)
    nperseg = min(wanted, n)
    nfft = max(wanted, nperseg)  # zero-pad a too-short signal to the wanted bin spacing
    noverlap = nperseg // 2
    f, P = welch(arr, rate, nperseg, noverlap, nfft)
    step = nperseg - noverlap
    info = {
        "window": "hann",
        "nperseg": nperseg,
        "noverlap": noverlap,
        "nfft": nfft,
        "detrend": "constant",
        "resolution_hz": rate / nperseg,
        "bin_hz": rate / nfft,
        "n_segments": 1 + (n - nperseg) // step,
    }
    return f, P, info


def band_energy(f: Any, P: Any, f_lo: float, f_hi: float) -> np.ndarray | float:
    """Integral of a PSD over ``[f_lo, f_hi]`` by the trapezoid rule, per column [u^2].

    The PSD is taken as piecewise linear between bins; the band edges are interpolated, so
    the integral is additive: ``band_energy(f, P, a, b) + band_energy(f, P, b, c) ==
    band_energy(f, P, a, c)``.  The band is clipped to ``[f[0], f[-1]]``.
    Returns a float for ``(m,)`` ``P`` and a ``(k,)`` array for ``(m, k)``.
    """
    fa = np.asarray(f, dtype=float)
    Pa = np.asarray(P, dtype=float)
    if fa.ndim != 1 or Pa.shape[0] != fa.shape[0] or Pa.ndim not in (1, 2):
        raise InputError("P", f"shapes do not match: f {fa.shape}, P {Pa.shape}")
    if not f_hi >= f_lo:
        raise InputError("f_hi", f"band [{f_lo}, {f_hi}] Hz is empty")
    if np.any(np.diff(fa) <= 0):
        raise InputError("f", "frequencies must increase")
    lo = max(float(f_lo), fa[0])
    hi = min(float(f_hi), fa[-1])
    P2 = Pa.reshape(fa.shape[0], -1)
    if hi <= lo:
        out = np.zeros(P2.shape[1])
    else:
        inside = (fa > lo) & (fa < hi)
        grid = np.concatenate([[lo], fa[inside], [hi]])
        vals = np.vstack([
            np.array([np.interp(lo, fa, P2[:, j]) for j in range(P2.shape[1])])[None, :],
            P2[inside],
            np.array([np.interp(hi, fa, P2[:, j]) for j in range(P2.shape[1])])[None, :],
        ])
        out = np.trapezoid(vals, grid, axis=0)
    return float(out[0]) if Pa.ndim == 1 else out
