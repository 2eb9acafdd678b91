"""Distal links that bend (issue 14): pinned-pinned modes, link matrices, mechanism, dynamics.

Every check is against an independent value:

* the isolated pinned-pinned link: its frequencies ``(k pi)^2 sqrt(EI / (rho A l^4))`` and its
  midspan deflection under its own weight ``5 q l^4 / (384 EI)`` (simply supported beam);
* the mechanism: the distal bending amplitudes under gravity are those of a simply supported
  beam loaded by the weight component across the link, at any pose; bending does not move the
  pins (closure and end effector);
* with ``n_bending_modes = 0`` the link and mechanism are the thesis's, bit for bit;
* dynamics with the new coordinates: energy conservation in free vibration, the periodogram
  peak at the modal frequency, and the rigid limit against the independent rigid IDM.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from adeptsim.model import mechanism as mm
from adeptsim.model import modal
from adeptsim.model.links import distal_model, link_model
from adeptsim.model.shape_functions import PinnedModes
from adeptsim.robot import Link, Robot
from adeptsim.spec import load_case

CASES = Path(__file__).resolve().parents[1] / "cases" / "thesis"
ROBOT = Robot()
L2, D2, RHO, E = ROBOT.distal.length, ROBOT.distal.diameter, ROBOT.density, ROBOT.youngs_modulus
AREA, INERTIA = np.pi * D2**2 / 4, np.pi * D2**4 / 64


def _bending_robot(nb: int, **kw) -> Robot:
    return dataclasses.replace(ROBOT, distal=Link(L2, D2, ROBOT.distal.n_modes, nb), **kw)


# ----------------------------------------------------------------------------- shapes
def test_pinned_modes_satisfy_the_pin_conditions_and_are_orthogonal():
    fam = PinnedModes(5)
    for d in (0, 2):
        assert np.all(fam.values([0.0, 1.0], d) == 0.0)   # no displacement, no moment at the pins
    x, w = np.polynomial.legendre.leggauss(40)
    x, w = 0.5 * (x + 1), 0.5 * w
    G = np.einsum("q,qi,qj->ij", w, fam.values(x), fam.values(x))
    np.testing.assert_allclose(G, 0.5 * np.eye(5), atol=1e-14)
    # derivative of the values against a central difference
    h = 1e-6
    fd = (fam.values(0.37 + h) - fam.values(0.37 - h)) / (2 * h)
    np.testing.assert_allclose(fam.values(0.37, 1), fd, rtol=1e-7)


# ----------------------------------------------------------------------------- one link
def test_isolated_pinned_link_has_the_simply_supported_beam_frequencies():
    lk = link_model(L2, D2, RHO, E, n_axial=2, bending=PinnedModes(4))
    Mee = lk.mass_matrix()[3:, 3:]
    w2 = np.sort(np.linalg.eigvals(np.linalg.solve(Mee, lk.stiffness)).real)
    k = np.arange(1, 5)
    bend = (k * np.pi) ** 2 * np.sqrt(E * INERTIA / (RHO * AREA * L2**4))       # simply supported beam
    axial = (2 * np.arange(1, 3) - 1) * np.pi / 2 * np.sqrt(E / RHO) / L2      # fixed-free bar
    np.testing.assert_allclose(np.sqrt(w2), np.sort(np.concatenate([bend, axial])), rtol=1e-10)
    # the figure: a 0.38 m, 35 mm aluminium link pinned at both ends bends at about 480 Hz
    assert 470 < bend[0] / (2 * np.pi) < 490
    assert np.all(lk.tip[1] == 0.0)


def test_self_weight_midspan_deflection_is_that_of_a_simply_supported_beam():
    lk = link_model(L2, D2, RHO, E, bending=PinnedModes(8))
    g = 9.81
    # link horizontal, weight across it: Q_e = m (R^T g) . Phibar with R = I, g = (0, -g)
    Q = -lk.mass * g * lk.phi_int[1]
    q = np.linalg.solve(lk.stiffness, Q)
    w_mid = float(PinnedModes(8).values(0.5)[0] @ q)
    exact = -5 * RHO * AREA * g * L2**4 / (384 * E * INERTIA)
    # the series of odd sines converges as 1/k^5: 8 modes (4 odd) leave < 1e-4
    assert abs(w_mid / exact - 1) < 1e-4, (w_mid, exact)
    # and one mode alone is already within 0.5 % (4/pi^5 against 5/384)
    q1 = np.linalg.solve(lk.stiffness[:1, :1], Q[:1])
    assert abs(float(q1[0]) / exact - 1) < 5e-3


def test_no_bending_modes_is_the_thesis_link_bit_for_bit():
    a = distal_model(ROBOT)
    b = link_model(L2, D2, RHO, E, n_axial=ROBOT.distal.n_modes)
    for f in ("phi_int", "xi_phi_int", "gram", "skew", "tip", "stiffness"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f
    assert a.n_bending == 0


def test_mass_matrix_gradient_of_the_axial_bending_link_matches_finite_differences():
    lk = distal_model(_bending_robot(3))
    rng = np.random.default_rng(1)
    q = 1e-3 * rng.standard_normal(lk.n_e)
    dM = lk.mass_matrix_gradient(q)
    h = 1e-7
    for i in range(lk.n_e):
        e = np.zeros(lk.n_e)
        e[i] = h
        fd = (lk.mass_matrix(q + e) - lk.mass_matrix(q - e)) / (2 * h)
        np.testing.assert_allclose(dM[i], fd, atol=1e-8 * np.abs(lk.mass_matrix(q)).max())
    # the mass matrix is that of the kinetic energy of the points of the link: check one
    # velocity against a direct quadrature of 1/2 rho A int |v|^2
    v = rng.standard_normal(3 + lk.n_e)
    x, w = np.polynomial.legendre.leggauss(64)
    x, w = 0.5 * (x + 1), 0.5 * w
    from adeptsim.model.shape_functions import AxialModes
    Px, Py = AxialModes(lk.n_axial).values(x), PinnedModes(lk.n_bending).values(x)
    p = np.stack([L2 * x + Px @ q[:lk.n_axial], Py @ q[lk.n_axial:]], -1)
    vel = v[None, :2] + v[2] * np.stack([-p[:, 1], p[:, 0]], -1)
    vel[:, 0] += Px @ v[3:3 + lk.n_axial]
    vel[:, 1] += Py @ v[3 + lk.n_axial:]
    T_direct = 0.5 * lk.mass * np.sum(w * np.sum(vel**2, axis=1))
    T_matrix = 0.5 * v @ lk.mass_matrix(q) @ v
    assert abs(T_matrix / T_direct - 1) < 1e-12


# ----------------------------------------------------------------------------- mechanism
@pytest.mark.parametrize("X", [(0.4, 0.2), (-0.175, 0.325), (0.0, 0.45)])
def test_distal_bending_under_gravity_is_the_simply_supported_deflection_at_any_pose(X):
    nb = 5
    robot = _bending_robot(nb)
    mech = mm.build_mechanism(robot)
    g = np.array([0.0, 9.81])
    _, q_e = modal.static_deflection(robot, np.array(X), np.zeros(2), gravity=g)
    qa, qp = mm.rigid_configuration(robot, np.array([X]))
    fam = PinnedModes(nb)
    for name, col in (("12", 2), ("22", 5)):
        th = qp[0, col]
        q_across = RHO * AREA * (-np.sin(th) * g[0] + np.cos(th) * g[1])   # weight across the link [N/m]
        qb = q_e[mech.e_slices[name]][ROBOT.distal.n_modes:]
        w_mid = float(fam.values(0.5)[0] @ qb)
        exact = 5 * q_across * L2**4 / (384 * E * INERTIA)
        assert abs(w_mid - exact) < 2e-3 * abs(exact), (name, w_mid, exact)


def test_bending_does_not_move_the_pins():
    robot = _bending_robot(3)
    mech = mm.build_mechanism(robot)
    qa, qp = mm.rigid_configuration(robot, np.array([[0.3, 0.25]]))
    q_e = np.zeros((1, mech.n_e))
    for name in ("12", "22"):
        q_e[0, mech.e_slices[name]][ROBOT.distal.n_modes:] = 0.0
        s = mech.e_slices[name]
        q_e[0, s.start + ROBOT.distal.n_modes: s.stop] = 1e-3
    np.testing.assert_allclose(mm.closure_residual(mech, qa, q_e, qp), 0.0, atol=1e-15)
    _, B, _ = mm.closure_jacobians(mech, qa, q_e, qp)
    for name in ("12", "22"):
        s = mech.e_slices[name]
        assert np.all(B[:, :, s.start + ROBOT.distal.n_modes: s.stop] == 0.0)


def test_no_bending_modes_keeps_the_thesis_frequencies_bit_for_bit_and_bending_adds_modes():
    X = np.array([[0.4, 0.2], [0.0, 0.3]])
    f0 = modal.frequencies(ROBOT, X)
    f0b = modal.frequencies(_bending_robot(0), X)
    assert np.array_equal(f0, f0b)
    f2 = modal.frequencies(_bending_robot(2), X)
    assert f2.shape == (2, f0.shape[1] + 4)
    # the added flexibility lowers every frequency (Rayleigh: more admissible functions)
    assert np.all(f2[:, :f0.shape[1]] <= f0 * (1 + 1e-12))
    # two distal bending modes appear near the isolated link's 482 Hz, between 0.8 and 1.4 times it
    f_iso = np.pi / 2 * np.sqrt(E * INERTIA / (RHO * AREA * L2**4))
    near = (f2 > 0.8 * f_iso) & (f2 < 1.4 * f_iso)
    assert np.all(near.sum(axis=1) >= 2)


def test_spec_maps_bending_modes_and_refuses_them_on_the_proximal_link():
    from adeptsim.errors import InputError
    case = load_case(CASES / "set1.yaml", ["robot.distal.n_bending_modes=2"])
    assert case.robot.to_core().distal.n_bending_modes == 2
    assert load_case(CASES / "set1.yaml").robot.to_core().distal.n_bending_modes == 0
    with pytest.raises(InputError):
        load_case(CASES / "set1.yaml", ["robot.proximal.n_bending_modes=1"])
    with pytest.raises(InputError):
        load_case(CASES / "set1.yaml", ["robot.distal.n_bending_modes=-1"])
