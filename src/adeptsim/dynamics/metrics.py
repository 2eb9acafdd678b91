"""Metrics of a simulated cycle (the definitions are in ``docs/metrics.md``).

Errors are actual minus desired, with the desired motion at rest at the place point after
``t_f``; the *cycle* is ``0 <= t <= t_f``, the *settle window* ``t_f < t <= t_f + hold_time``.
"""

from __future__ import annotations

import math

import numpy as np

from adeptsim.spectral import find_peaks, psd

__all__ = ["compute_metrics", "psd_peaks", "settling_time", "resolution_decimals", "PSD_FLOOR_HZ",
           "PSD_PROMINENCE", "PSD_RANGE_DB", "PSD_MAX_PEAKS"]

#: PSD peak search: lowest frequency [Hz]; prominence of a resonance [dB]: a peak must stand
#: this far above the higher of the two valleys that separate it from higher parts of the
#: spectrum (10 dB: ten times the power; the ripples of the forced response stand 1-7 dB);
#: the range below the highest peak in which peaks are sought [dB]; at most this many peaks.
PSD_FLOOR_HZ = 20.0
PSD_PROMINENCE = 10.0
PSD_RANGE_DB = 60.0
PSD_MAX_PEAKS = 6


def resolution_decimals(df: float) -> int:
    """Decimals a frequency known to ``df`` [Hz] supports: 0 for 2 Hz, 1 for 0.5 Hz, 2 for 0.05 Hz."""
    return max(0, math.ceil(-math.log10(df) - 1e-9)) if df > 0 and math.isfinite(df) else 0


def psd_peaks(q_e: np.ndarray, rate: float) -> tuple[list[float], np.ndarray, np.ndarray]:
    """PSD of ``q_e`` summed over the coordinates and its resonance peaks: local maxima above
    ``PSD_FLOOR_HZ`` of the PSD in dB with a prominence of at least ``PSD_PROMINENCE`` dB,
    within ``PSD_RANGE_DB`` of the highest; the ``PSD_MAX_PEAKS`` highest, in ascending
    frequency, each at its bin's frequency rounded to the decimals the bin spacing
    ``rate / nfft`` supports (docs/metrics.md)."""
    f, P, info = psd(q_e, rate)
    total = P.sum(axis=1) if P.ndim == 2 else P
    sel = f >= PSD_FLOOR_HZ
    fs, Ps = f[sel], total[sel]
    if Ps.size < 3 or not np.any(Ps > 0):
        return [], f, total
    top = float(Ps.max())
    level = 10.0 * np.log10(np.maximum(Ps, top * 1e-30) / top)   # dB below the highest bin
    idx = find_peaks(level, prominence=PSD_PROMINENCE)
    idx = idx[level[idx] >= -PSD_RANGE_DB]
    idx = np.sort(idx[np.argsort(level[idx], kind="stable")[::-1][:PSD_MAX_PEAKS]])
    dec = resolution_decimals(float(info["bin_hz"]))
    return [round(float(x), dec) for x in fs[idx]], f, total


def settling_time(t, err, i_f, band) -> float:
    after = np.arange(i_f + 1, t.size)
    if after.size == 0:
        return float("nan")
    outside = np.flatnonzero(err[i_f:] > band)
    if outside.size == 0:
        return 0.0
    last = i_f + int(outside[-1])
    if last == t.size - 1:
        return float("inf")
    return float(t[last + 1] - t[i_f])


def compute_metrics(res_t, tau, q_e, X_des, V_des, A_des, X_act, V_act, A_act, X_static, i_f, band, uniform, h):
    """The metrics dict of :class:`SimulationResult` (module docstring)."""
    n = res_t.size
    cyc = slice(0, i_f + 1)
    settle = np.arange(i_f + 1, n)
    settle = settle[res_t[settle] > res_t[i_f]]
    ea = A_act - A_des
    X_place = X_des[i_f]
    nan = float("nan")

    def mx(v):
        return float(np.max(v)) if v.size else nan

    dev = np.linalg.norm(X_act - X_static[None, :], axis=1)
    peaks, _, _ = psd_peaks(q_e[uniform], 1.0 / h)
    return {
        "max_torque_nm": [float(x) for x in np.max(np.abs(tau), axis=0)],
        "rms_accel_error_m_s2": float(np.sqrt(np.mean(np.sum(ea[cyc] ** 2, axis=1)))),
        "max_deflection_m": float(np.max(np.abs(q_e))),
        "max_position_error_m": float(np.max(np.linalg.norm(X_act - X_des, axis=1))),
        "terminal_position_error_m": [float(x) for x in X_act[i_f] - X_place],
        "terminal_velocity_error_m_s": [float(x) for x in V_act[i_f]],
        "terminal_accel_error_m_s2": [float(x) for x in A_act[i_f]],
        "residual_position_m": mx(np.linalg.norm(X_act[settle] - X_place, axis=1)),
        "residual_velocity_m_s": mx(np.linalg.norm(V_act[settle], axis=1)),
        "residual_accel_m_s2": mx(np.linalg.norm(A_act[settle], axis=1)),
        "static_offset_m": float(np.linalg.norm(X_static - X_place)),
        "residual_vibration_m": mx(dev[settle]),
        "settling_time_s": settling_time(res_t, dev, i_f, band) if settle.size else nan,
        "max_speed_m_s": float(np.max(np.linalg.norm(V_act, axis=1))),
        "max_accel_m_s2": float(np.max(np.linalg.norm(A_act, axis=1))),
        "max_speed_desired_m_s": float(np.max(np.linalg.norm(V_des, axis=1))),
        "max_accel_desired_m_s2": float(np.max(np.linalg.norm(A_des, axis=1))),
        "psd_peaks_hz": peaks,
        "n_steps": int(n - 1),
        "dt_s": float(h),
    }
