"""Figures of a sweep table: the heat-map grid (means per cell) and the PNGs."""

from __future__ import annotations

import numpy as np
import pytest

from adeptsim.errors import InputError
from conftest import small_sweep_table


def test_grid_mean_averages_each_cell_and_leaves_failures_empty():
    from adeptsim.plot.sweep_figures import grid_mean  # matplotlib: imported where used, not at collection

    x = [1.0, 2.0, 1.0, 2.0, 1.0, 2.0]
    y = ["a", "a", "b", "b", "a", "b"]
    v = [1.0, 2.0, 3.0, 4.0, 5.0, np.nan]
    xs, ys, Z, n = grid_mean(x, y, v)
    assert xs == [1.0, 2.0] and ys == ["a", "b"]
    assert Z[0].tolist() == [3.0, 2.0] and Z[1].tolist() == [3.0, 4.0] and n.tolist() == [[2, 1], [1, 1]]
    xs, ys, Z, n = grid_mean([1.0], [2.0], [np.nan])
    assert np.isnan(Z[0, 0]) and n[0, 0] == 0


def test_labels_carry_units():
    from adeptsim.plot.sweep_figures import metric_label

    assert metric_label("max_torque_nm_1") == "max torque, right [N m]"
    assert metric_label("frequencies_hz_0_0") == "frequency f1, point 1 [Hz]"
    assert metric_label("residual_vibration_m") == "residual vibration [m]"


def test_figures_from_a_table(tmp_path):
    from adeptsim.plot.sweep_figures import draw_sweep_figures

    # a closed-form metric: m = payload / tf^2 (x2 for bang-bang)
    small_sweep_table(tmp_path, "max_torque_nm_0", lambda p, tf, law: p / tf**2 * (2 if law == "bangbang" else 1))
    figs = draw_sweep_figures(tmp_path / "sweep.h5", "payload", "profile.cycle_time", "max_torque_nm_0",
                              tmp_path / "figures")
    assert [f.suffix for f in figs] == [".png", ".png"]
    assert all(f.stat().st_size > 10_000 for f in figs)
    with pytest.raises(InputError, match="max_torque_nm_0"):
        draw_sweep_figures(tmp_path / "sweep.h5", "payload", "profile.cycle_time", "nope", tmp_path / "f2")
