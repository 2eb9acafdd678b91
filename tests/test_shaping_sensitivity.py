"""Issue 10, "done when": sensitivity of the shapers to frequency error, from the elastic
simulation (Young's modulus x r^2, so every frequency is r x its design value)."""

from __future__ import annotations

import numpy as np

from adeptsim.spec import load_case
from adeptsim.stages.shape_stage import sensitivity_curves


def test_zv_mode_1_follows_the_undamped_closed_form():
    """ZV on mode 1: shaped / unshaped amplitude of mode 1 = |cos(pi r / 2)| (0.31 at 0.8, 1.2)."""
    case = load_case("cases/thesis/set2.yaml", ["profile.law=bangbang", "sampling.rate=10000"])  # 100 us steps
    r = np.array([0.8, 1.2])
    out = sensitivity_curves(case, ["zv"], r, modes=(1,), space="task")
    mode1 = np.array(out["shapers"]["zv"]["modal_ratio"])[:, 0]
    np.testing.assert_allclose(mode1, np.abs(np.cos(np.pi * r / 2)), atol=0.1)


def test_ei_below_zv_where_zv_exceeds_ten_percent():
    case = load_case("cases/thesis/set2.yaml", ["profile.law=bangbang", "sampling.rate=10000"])  # 100 us steps
    out = sensitivity_curves(case, ["zv", "ei"], [0.8, 1.2], modes=(1, 2), space="task")
    zv, ei = (np.array(out["shapers"][s]["relative_residual"]) for s in ("zv", "ei"))
    big = zv > 0.10
    assert big.any()
    assert np.all(ei[big] < zv[big]), (zv, ei)
