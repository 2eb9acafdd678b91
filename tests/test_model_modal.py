"""Frequencies and static deflections (section 2.3) against Tables 2.3, 2.5, 2.6 and 4.1.1/4.2.1."""

import numpy as np
import pytest
import scipy.linalg

from adeptsim import reference
from adeptsim.errors import InputError, ReachError
from adeptsim.model import mechanism as mm
from adeptsim.model import modal
from adeptsim.robot import Robot

ROBOT = Robot()
REF = reference.load()


def _table(name):
    t = REF[name]
    return np.array(t["points"], dtype=float), np.array(t["amm"], dtype=float)


def test_table_2_3_amm_frequencies():
    # Table 2.3, AMM columns: 3 bending modes per proximal link, 3 axial per distal link
    X, f_ref = _table("table_2_3")
    f = modal.frequencies(ROBOT, X, n=3)
    assert f.shape == (6, 3)
    np.testing.assert_allclose(f, f_ref, rtol=1e-3)
    # in fact they agree to about 0.02 %
    assert np.max(np.abs(f / f_ref - 1)) < 3e-4


@pytest.mark.parametrize("name", ["table_2_5", "table_2_6"])
def test_tables_2_5_2_6_amm_deflections(name):
    X, d_ref = _table(name)
    load = np.array(REF[name]["load_n"])
    dX, q_e = modal.static_deflection(ROBOT, X, load)
    assert dX.shape == (6, 2) and q_e.shape == (6, 12)
    d = dX * 1e6  # [um]
    near_zero = np.abs(d_ref) < 0.01
    np.testing.assert_allclose(d[~near_zero], d_ref[~near_zero], rtol=2e-3)
    np.testing.assert_allclose(d[near_zero], d_ref[near_zero], atol=0.01)
    assert np.max(np.abs(d[~near_zero] / d_ref[~near_zero] - 1)) < 1e-3  # about 0.08 % at worst


def test_linear_deflection_is_reciprocal_and_close():
    X, _ = _table("table_2_5")
    dx, qx = modal.static_deflection(ROBOT, X, [100.0, 0.0], linear=True)
    dy, qy = modal.static_deflection(ROBOT, X, [0.0, 100.0], linear=True)
    # Maxwell-Betti: the linear compliance is symmetric
    np.testing.assert_allclose(dx[:, 1], dy[:, 0], rtol=1e-10, atol=1e-18)
    dxn, _ = modal.static_deflection(ROBOT, X, [100.0, 0.0])
    np.testing.assert_allclose(dxn, dx, atol=2e-8)  # geometric nonlinearity ~0.01 um
    # example of docs/thesis_account.md: [0.5, 0.1], Fx = 100 N -> (15.08, -14.05) um (Table 2.5, AMM, rounded)
    np.testing.assert_allclose(dx[0] * 1e6, [15.08, -14.05], atol=0.01)
    # q_e = K^-1 J_x^T F, energy balance F.dX = q_e^T K q_e
    K = mm.build_mechanism(ROBOT).stiffness
    np.testing.assert_allclose(dx @ [100.0, 0.0], np.einsum("ni,ij,nj->n", qx, K, qx), rtol=1e-10)


def test_static_deflection_with_gravity_adds_the_weight():
    X = np.array([0.1, 0.35])
    g = np.array([0.0, 9.81])
    d0, _ = modal.static_deflection(ROBOT, X, [0.0, 0.0], payload=2.0, gravity=g, linear=True)
    d1, _ = modal.static_deflection(ROBOT, X, 2.0 * g, linear=True)
    d2, _ = modal.static_deflection(ROBOT, X, [0.0, 0.0], payload=0.0, gravity=g, linear=True)
    np.testing.assert_allclose(d0, d1 + d2, rtol=1e-12)
    assert d2[1] > 0  # the links' own weight pulls the effector along +y


def _thesis_path(n=121):
    """Adept cycle placement of docs/thesis_account.md: traverse y = 0.30 from x = -0.175 to 0.175, pick and
    place 25 mm further from the base (y = 0.325), sharp corners."""
    leg = np.linspace(0.325, 0.30, 11)
    return np.vstack([
        np.column_stack([np.full(11, -0.175), leg]),
        np.column_stack([np.linspace(-0.175, 0.175, n), np.full(n, 0.30)]),
        np.column_stack([np.full(11, 0.175), leg[::-1]]),
    ])


def test_frequency_bands_along_the_cycle_with_100_g():
    # section 4.1.1: 126 +/- 2 Hz with a 100 g tool (f3 1912 +/- ...)
    f = modal.frequencies(ROBOT, _thesis_path(), payload=0.1, n=3)
    assert np.all(np.abs(f[:, 0] - 126.0) <= 3.0), (f[:, 0].min(), f[:, 0].max())
    assert np.all(np.abs(f[:, 2] - 1912.0) <= 10.0), (f[:, 2].min(), f[:, 2].max())


def test_frequency_bands_along_the_cycle_with_6_kg():
    # section 4.2.1: 58 +/- 1, 80 +/- 6, 1823 +/- 13 Hz with 6 kg
    f = modal.frequencies(ROBOT, _thesis_path(), payload=6.0, n=3)
    assert np.all(np.abs(f[:, 0] - 58.0) <= 2.0), (f[:, 0].min(), f[:, 0].max())
    assert np.all(np.abs(f[:, 1] - 80.0) <= 8.0), (f[:, 1].min(), f[:, 1].max())
    assert np.all(np.abs(f[:, 2] - 1823.0) <= 20.0), (f[:, 2].min(), f[:, 2].max())


def test_mirror_symmetry_of_the_working_mode():
    rng = np.random.default_rng(3)
    X = np.column_stack([rng.uniform(0.0, 0.4, 50), rng.uniform(0.15, 0.55, 50)])
    X = X[modal.reachable(ROBOT, X) & modal.reachable(ROBOT, X * [-1, 1])]
    f = modal.frequencies(ROBOT, X)
    fm = modal.frequencies(ROBOT, X * [-1, 1])
    np.testing.assert_allclose(f, fm, rtol=1e-10)


def test_frequencies_fall_as_tool_mass_grows():
    X = np.array([[0.0, 0.3], [0.2, 0.45], [-0.3, 0.2], [0.5, 0.1]])
    masses = [0.0, 0.1, 1.0, 6.0, 10.0, 100.0]
    f = np.stack([modal.frequencies(ROBOT, X, m) for m in masses])  # (mass, point, mode)
    assert np.all(np.diff(f, axis=0) <= 1e-9 * f[:-1])
    assert np.all(np.diff(f[:, :, 0], axis=0) < 0)  # the first one strictly


def test_tool_mass_medians_figure_2_13():
    # Sec. 2.3.2 / figure 2.13: "major frequencies in the workspace are 130, 100, 40 and 15 Hz"
    # for 0, 1, 10 and 100 kg.  Median of f1 over the central workspace |x| <= 0.25, 0.2 <= y <= 0.5.
    xs, ys = np.linspace(-0.25, 0.25, 26), np.linspace(0.2, 0.5, 16)
    XX, YY = np.meshgrid(xs, ys)
    X = np.column_stack([XX.ravel(), YY.ravel()])
    for mass, f_ref in ((0.0, 130.0), (1.0, 100.0), (10.0, 40.0), (100.0, 15.0)):
        f1 = modal.frequencies(ROBOT, X, mass, n=1, unreachable="nan")[:, 0]
        med = np.nanmedian(f1)
        assert abs(med / f_ref - 1) <= 0.25, (mass, med)


def test_batched_eigensolver_matches_scipy_per_point():
    X = np.array([[0.5, 0.1], [0.0, 0.6], [-0.25, 0.33]])
    res = modal.mode_shapes(ROBOT, X, payload=1.0)
    Mf, K = modal.modal_matrices(ROBOT, X, payload=1.0)
    for k in range(len(X)):
        w2, U = scipy.linalg.eigh(K, Mf[k])
        np.testing.assert_allclose(res.frequencies[k], np.sqrt(w2) / (2 * np.pi), rtol=1e-9)
        u = res.shapes[k]
        np.testing.assert_allclose(u.T @ Mf[k] @ u, np.eye(12), atol=1e-9)
        np.testing.assert_allclose(u.T @ K @ u, np.diag(w2), rtol=1e-8, atol=1e-6 * w2.max())
    assert res.end_effector.shape == (3, 2, 12)


def test_single_point_and_subsets():
    f1 = modal.frequencies(ROBOT, [0.5, 0.1], n=2)
    assert f1.shape == (2,)
    r = modal.mode_shapes(ROBOT, [0.5, 0.1], n=3)
    assert r.frequencies.shape == (3,) and r.shapes.shape == (12, 3) and r.end_effector.shape == (2, 3)
    dX, q_e = modal.static_deflection(ROBOT, [0.5, 0.1], [100.0, 0.0])
    assert dX.shape == (2,) and q_e.shape == (12,)


def test_unreachable_points():
    X = np.array([[0.0, 0.3], [0.9, 0.1], [0.1, 0.4]])
    with pytest.raises(ReachError, match=r"point 1.*out of reach"):
        modal.frequencies(ROBOT, X)
    f = modal.frequencies(ROBOT, X, n=3, unreachable="nan")
    assert np.isnan(f[1]).all() and np.isfinite(f[[0, 2]]).all()
    np.testing.assert_allclose(f[[0, 2]], modal.frequencies(ROBOT, X[[0, 2]], n=3))
    with pytest.raises(ReachError):
        modal.static_deflection(ROBOT, X, [1.0, 0.0])
    assert np.isnan(modal.frequencies(ROBOT, [[2.0, 2.0], [0.0, -2.0]], unreachable="nan")).all()
    with pytest.raises(InputError):
        modal.frequencies(ROBOT, X, unreachable="skip")
    with pytest.raises(InputError):
        modal.frequencies(ROBOT, X[:1], n=13)


def test_more_modes_lower_the_frequencies():
    # Rayleigh-Ritz: enlarging the basis can only lower each frequency
    from adeptsim.robot import Link

    X = np.array([[0.35, 0.3], [0.0, 0.6]])
    prev = None
    for n in (1, 2, 3, 4):
        r = Robot(proximal=Link(0.24, 0.035, n), distal=Link(0.38079, 0.035, n))
        f = modal.frequencies(r, X, n=3)
        if prev is not None:
            assert np.all(f <= prev * (1 + 1e-10))
        prev = f
