"""Dynamics with distal bending coordinates (issue 14), each against an independent value.

The engine (:mod:`adeptsim.dynamics`) treats every link through its :class:`LinkModel`, so the
new coordinates need no change there; these tests check that the result is physical:

* free vibration released from the static deflection: energy conserved, and the distal
  bending coordinates ring at a natural frequency of the modal analysis;
* rigid limit: a 1e4 times stiffer robot with distal bending needs the torques of the
  independent rigid inverse dynamic model (:mod:`adeptsim.dynamics.rigid`).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from adeptsim.dynamics import idm
from adeptsim.dynamics.rigid import rigid_inverse_dynamics
from adeptsim.dynamics.simulate import rigid_motion, simulate_cycle
from adeptsim.model import mechanism as mm
from adeptsim.model import modal
from adeptsim.spec import load_case
from adeptsim.binding import build_law, build_path
from adeptsim.trajectory import sample_trajectory

CASES = Path(__file__).resolve().parents[1] / "cases" / "thesis"


class _Rest:
    """A trajectory at rest at one point for ``duration`` (actuators held still)."""

    def __init__(self, X, duration, rate):
        self.t = np.arange(int(round(duration * rate)) + 1) / rate
        self.position = np.repeat(np.asarray(X, dtype=float)[None, :], self.t.size, axis=0)
        self.velocity = np.zeros_like(self.position)
        self.acceleration = np.zeros_like(self.position)


def _case(overrides=("robot.distal.n_bending_modes=2",)):
    return load_case(CASES / "set1.yaml", list(overrides))


def test_free_vibration_with_distal_bending_conserves_energy_and_rings_at_a_modal_frequency():
    case = _case()
    robot, m = case.robot.to_core(), case.payload
    X0 = np.array(case.path.pick)
    mech = mm.build_mechanism(robot)
    rate, duration = 20_000.0, 0.25
    rest = _Rest(X0, duration, rate)
    rig = rigid_motion(robot, rest.t[:1], rest.position[:1], rest.velocity[:1], rest.acceleration[:1])
    qe0, _ = idm.static_equilibrium(mech, rig["q_a"], rig["q_p"], payload=m, gravity=np.array(case.gravity))
    s = mech.e_slices["12"]
    nb = robot.distal.n_bending_modes
    assert abs(qe0[0, s.stop - nb]) > 0     # gravity bends the distal link: the modes are excited
    res = simulate_cycle(robot, rest, payload=m, gravity=(0.0, 0.0), hold_time=0.0, dt=1.0 / rate,
                         initial_q_e=qe0[0])
    red = idm.reduced_dynamics(mech, rig["q_a"], None, rig["q_p"], np.zeros((1, 2)), payload=m)
    M, K = red.M[0, 2:, 2:], np.asarray(mech.stiffness)
    kin = 0.5 * np.einsum("ni,ij,nj->n", res.qd_e, M, res.qd_e)
    E = kin + 0.5 * np.einsum("ni,ij,nj->n", res.q_e, K, res.q_e)
    assert np.max(np.abs(E / E[0] - 1.0)) < 1e-3
    assert kin.max() > 0.5 * E[0]
    # the first distal bending coordinate rings at one of the modal frequencies
    f_modal = modal.frequencies(robot, X0, payload=m)
    from scipy import signal  # here, not at the top: its import costs every collecting worker seconds

    f, P = signal.periodogram(res.q_e[:, s.stop - nb], fs=rate, nfft=2**18, window="hann")
    band = f > 300.0                           # above the two proximal-dominated modes
    f_peak = float(f[band][np.argmax(P[band])])
    assert np.min(np.abs(f_modal - f_peak) / f_modal) < 0.02, (f_peak, f_modal[:6])


def test_a_stiff_robot_with_distal_bending_needs_the_torques_of_the_rigid_model():
    case = _case()
    traj = sample_trajectory(build_path(case.path), build_law(case), case.profile.cycle_time, case.sampling.rate)
    stiff = dataclasses.replace(case.robot.to_core(), youngs_modulus=case.robot.youngs_modulus * 1e4)
    assert stiff.distal.n_bending_modes == 2
    res = simulate_cycle(stiff, traj, payload=case.payload, gravity=case.gravity)
    assert res.q_e.shape[1] == mm.build_mechanism(stiff).n_e == 2 * 3 + 2 * (3 + 2)
    cyc = slice(0, res.i_f + 1)
    tau_rigid = rigid_inverse_dynamics(stiff, res.X_desired[cyc], res.V_desired[cyc], res.A_desired[cyc],
                                       payload=case.payload, gravity=case.gravity)
    peak = np.max(np.abs(tau_rigid), axis=0)
    err = np.max(np.abs(res.tau[cyc] - tau_rigid), axis=0)
    assert np.all(err < 5e-3 * peak), err / peak
