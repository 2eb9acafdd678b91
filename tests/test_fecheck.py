"""The FE cross-check (issue 14): the Exudyn model against closed forms, the AMM against it, the CLI.

* FE model alone: a single pinned-pinned link meshed like the robot's links has the simply
  supported beam's frequencies (independent of the AMM);
* the AMM with distal bending modes: first four frequencies within 2 % of the FE model at
  the six points of Table 2.3 (the issue's "Done when"); without them the third is off by
  a factor of about four (the distal bending modes are missing);
* ``modal --frequencies 4`` against ``fecheck --point`` at the six Table 2.3 points (the
  issue's second "Done when"), through both commands;
* a short cycle replayed in the FE model: static torque at the start equals the AMM's, peak
  torque within 5 % (< 30 s);
* the four cycles of the issue (sets 1 and 2, poly7 and 1/8 trapezoid) replayed in full (marked
  slow, 15-60 s each): the nonlinear AMM with 2 distal bending modes within the issue's 5 % in
  peak torque and 10 % in residual vibration; the linearised one (the default) within them
  except the right motor of set 2 / trapezoid (+5.1 %, docs/convergence.md);
* CLI: JSON keys, labels, and the one-line install hint when Exudyn is missing.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

# Exudyn is a test dependency (pyproject.toml, [test]): without it this module fails to import
# (a broken test install), it does not skip
import exudyn

from adeptsim.cli import app
from adeptsim.fe.model import build_fe
from adeptsim.fe.modal import fe_modes
from adeptsim.model import modal
from adeptsim.reference import load as load_reference
from adeptsim.spec import load_case

CASES = Path(__file__).resolve().parents[1] / "cases" / "thesis"


def _robot(nb: int):
    return load_case(CASES / "ch2.yaml", [f"robot.distal.n_bending_modes={nb}"]).robot.to_core()


def test_fe_link_alone_has_the_pinned_pinned_beam_frequencies():
    """One link, pinned at 0 and held across at L: simply supported bending and fixed-free axial modes."""
    from exudyn import itemInterface as ii

    r = _robot(0)
    L, link, n_el = r.distal.length, r.distal, 8
    SC = exudyn.SystemContainer()
    mbs = SC.AddSystem()
    g = mbs.AddNode(ii.NodePointGround(referenceCoordinates=[0, 0, 0]))
    mg = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=g, coordinate=0))
    nodes = [mbs.AddNode(ii.NodePoint2DSlope1(referenceCoordinates=[L * k / n_el, 0, 1, 0])) for k in range(n_el + 1)]
    for a, b in zip(nodes[:-1], nodes[1:]):
        mbs.AddObject(ii.ObjectANCFCable2D(nodeNumbers=[a, b], length=L / n_el, massPerLength=r.density * link.area,
                                           bendingStiffness=r.youngs_modulus * link.second_moment,
                                           axialStiffness=r.youngs_modulus * link.area))
    for node, coords in ((nodes[0], (0, 1)), (nodes[-1], (1,))):
        for c in coords:
            mbs.AddObject(ii.CoordinateConstraint(markerNumbers=[mg, mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=node, coordinate=c))]))
    mbs.Assemble()
    from adeptsim.fe import modal as fm

    M, K, C = fm._matrices(type("F", (), {"mbs": mbs})())
    import scipy.linalg

    N = scipy.linalg.null_space(C)
    w2 = scipy.linalg.eigh(N.T @ K @ N, N.T @ M @ N, eigvals_only=True)
    f = np.sqrt(np.abs(w2)) / (2 * np.pi)
    bend = np.array([1, 2, 3]) ** 2 * np.pi / (2 * L**2) * np.sqrt(r.youngs_modulus * link.second_moment / (r.density * link.area))
    axial = np.sqrt(r.youngs_modulus / r.density) / (4 * L)      # the free end slides: a fixed-free bar
    np.testing.assert_allclose(f[:3], np.sort(np.append(bend, axial))[:3], rtol=1e-3)


def test_amm_with_distal_bending_matches_fe_at_the_table_2_3_points():
    pts = np.array(load_reference()["table_2_3"]["points"], dtype=float)
    rb, r0 = _robot(3), _robot(0)
    f_amm = modal.frequencies(rb, pts)[:, :4]
    f_thesis_model = modal.frequencies(r0, pts)[:, :4]
    for i, X in enumerate(pts):
        res = fe_modes(build_fe(rb, X, n_elements=4), rb, 4)
        f_fe = res["frequencies_hz"]
        assert np.all(np.abs(f_amm[i] / f_fe - 1) < 0.02), (X, f_amm[i], f_fe)
        assert res["labels"][:2] == ["proximal bending"] * 2 and res["labels"][2:4] == ["distal bending"] * 2
        # the thesis's model has no mode near the FE's distal bending modes
        assert f_thesis_model[i, 2] > 3 * f_fe[2]


@pytest.fixture(autouse=True)
def _scratch_cwd(tmp_path, monkeypatch):
    """The commands below write their upstream artefacts to ``outputs/`` of the working folder
    (also with ``-o``): a scratch folder, not the clone that ``make test`` runs in."""
    monkeypatch.chdir(tmp_path)


def _run(args):
    from typer.testing import CliRunner

    return CliRunner().invoke(app, args)


def test_fecheck_point_cli_prints_fe_and_amm_frequencies(tmp_path):
    res = _run(["fecheck", str(CASES / "ch2.yaml"), "--point", "0.4,0.2", "--elements", "4", "--json",
                "--set", "robot.distal.n_bending_modes=2", "-o", str(tmp_path / "fc.h5")])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout.strip().splitlines()[-1])
    row = out["points"][0]
    assert len(row["fe_frequencies_hz"]) == len(row["amm_frequencies_hz"]) == 6
    assert row["fe_modes"][:4] == row["amm_modes"][:4]
    assert max(abs(v) for v in row["rel_diff"][:4]) < 0.02
    assert (tmp_path / "fc.h5").exists()


def test_fecheck_without_exudyn_says_how_to_install_and_exits_2(monkeypatch):
    monkeypatch.setitem(sys.modules, "exudyn", None)     # import exudyn -> ImportError
    res = _run(["fecheck", str(CASES / "ch2.yaml"), "--point", "0.4,0.2"])
    assert res.exit_code == 2
    assert "pip install 'adeptsim[fe]'" in res.output
    assert "Traceback" not in res.output


def test_fecheck_bad_options_exit_2():
    res = _run(["fecheck", str(CASES / "ch2.yaml"), "--point", "0.4"])
    assert res.exit_code == 2 and "--point" in res.output
    res = _run(["fecheck", str(CASES / "ch2.yaml"), "--point", "0.4,0.2", "--dt", "1e-5"])
    assert res.exit_code == 2 and "--dt" in res.output
    res = _run(["fecheck", str(CASES / "ch2.yaml"), "--point", "0.4,0.2", "--nonlinear"])
    assert res.exit_code == 2 and "--nonlinear" in res.output


def test_short_cycle_replayed_in_fe_gives_the_amm_torques(tmp_path):
    sets = ["robot.distal.n_bending_modes=2", "profile.cycle_time=0.12", "simulation.hold_time=0.03",
            "sampling.rate=10000.0"]
    args = ["fecheck", str(CASES / "set1.yaml"), "--elements", "3", "--json", "-o", str(tmp_path / "fe.h5")]
    for s in sets:
        args += ["--set", s]
    res = _run(args)
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout.strip().splitlines()[-1])
    for k in ("fe_peak_torque_nm", "amm_peak_torque_nm", "fe_residual_vibration_m", "amm_residual_vibration_m",
              "fe_rms_accel_error_m_s2", "amm_rms_accel_error_m_s2", "fe_hold_max_deviation_m"):
        assert k in out
    assert all(abs(v) < 0.05 for v in out["rel_peak_torque"]), out["rel_peak_torque"]
    # the static equilibria of the two models at the place pose agree to a few percent of the deflection
    assert abs(out["fe_static_offset_m"] / out["amm_static_offset_m"] - 1) < 0.05
    assert out["amm_formulation"] == "linearised"


@pytest.mark.slow
def test_short_cycle_replayed_against_the_nonlinear_amm(tmp_path):
    """--nonlinear: the same FE replay against the nonlinear AMM (same q_a(t), so the same FE
    side); slow tier, since it replays the FE model a second time."""
    sets = ["robot.distal.n_bending_modes=2", "profile.cycle_time=0.12", "simulation.hold_time=0.03",
            "sampling.rate=10000.0"]
    args = ["fecheck", str(CASES / "set1.yaml"), "--elements", "3", "--json", "-o", str(tmp_path / "fe.h5")]
    for s in sets:
        args += ["--set", s]
    out = _json(_run(args))
    nl = _json(_run([str(tmp_path / "fe_nl.h5") if a == str(tmp_path / "fe.h5") else a for a in args] + ["--nonlinear"]))
    assert nl["amm_formulation"] == "nonlinear" and nl["fe_peak_torque_nm"] == out["fe_peak_torque_nm"]
    assert nl["amm_peak_torque_nm"] != out["amm_peak_torque_nm"]
    assert all(abs(v) < 0.05 for v in nl["rel_peak_torque"]), nl["rel_peak_torque"]


def _json(res):
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout.strip().splitlines()[-1])


def test_modal_four_frequencies_against_fecheck_point_at_the_table_2_3_points(tmp_path):
    """The issue's "Done when": ``modal`` (now with ``--frequencies 4``) with 2 distal bending modes
    against ``fecheck --point`` at the six Table 2.3 points, first four frequencies within 2 %."""
    pts = load_reference()["table_2_3"]["points"]
    pargs = [a for X, Y in pts for a in ("--point", f"{X},{Y}")]
    common = [str(CASES / "ch2.yaml"), "--set", "robot.distal.n_bending_modes=2", "--json", *pargs]
    amm = np.array(_json(_run(["modal", *common, "--frequencies", "4", "-o", str(tmp_path / "m.h5")]))["frequencies_hz"])
    fe_out = _json(_run(["fecheck", *common, "--elements", "8", "-o", str(tmp_path / "fe.h5")]))
    fe = np.array([row["fe_frequencies_hz"][:4] for row in fe_out["points"]])
    rel = amm / fe - 1
    print("\nmodal --frequencies 4 / fecheck --point - 1 [%] at the Table 2.3 points:")
    for X, r, fa in zip(pts, rel, amm):
        print(f"  {X}: " + ", ".join(f"{a:7.1f} Hz {100 * v:+.2f} %" for a, v in zip(fa, r)))
    assert amm.shape == (6, 4)
    assert np.all(np.abs(rel) < 0.02), rel
    assert all(row["fe_modes"][:4] == ["proximal bending"] * 2 + ["distal bending"] * 2 for row in fe_out["points"])


def test_modal_frequencies_option(tmp_path):
    """Default three columns, unchanged; ``--frequencies 4`` adds the fourth; out of 1..n_e: exit 2, nothing written."""
    base = ["modal", str(CASES / "ch2.yaml"), "--point", "0.4,0.2", "--json"]
    f3 = _json(_run(base + ["-o", str(tmp_path / "m3.h5")]))["frequencies_hz"][0]
    f4 = _json(_run(base + ["--frequencies", "4", "-o", str(tmp_path / "m4.h5")]))["frequencies_hz"][0]
    assert len(f3) == 3 and len(f4) == 4 and f4[:3] == f3 and f4[3] > f3[2]
    for bad in ("0", "13"):                        # ch2.yaml: 3 + 3 modes per leg, n_e = 12
        res = _run(base + ["--frequencies", bad, "-o", str(tmp_path / "bad.h5")])
        assert res.exit_code == 2 and "--frequencies" in res.output and "1 to 12" in res.output
        assert "Traceback" not in res.output and not (tmp_path / "bad.h5").exists()


ISSUE_RUNS = {
    "set1-poly7": ("set1", []),
    "set1-trap8": ("set1", ["profile.law=trapezoid", "profile.accel_fraction=0.125"]),
    "set2-poly7": ("set2", []),
    "set2-trap8": ("set2", ["profile.law=trapezoid", "profile.accel_fraction=0.125"]),
}


@pytest.mark.slow
@pytest.mark.parametrize("run", list(ISSUE_RUNS))
def test_issue_cycles_replayed_in_fe_within_the_bounds(run):
    """The issue's first "Done when" on its four cycles, FE with 4 elements per link at the case's step."""
    from adeptsim.dynamics.simulate import simulate_cycle
    from adeptsim.fe.replay import replay
    from adeptsim.binding import build_law, build_path
    from adeptsim.stages.fecheck_stage import compare
    from adeptsim.trajectory import sample_trajectory

    name, extra = ISSUE_RUNS[run]
    case = load_case(CASES / f"{name}.yaml", extra + ["robot.distal.n_bending_modes=2"])
    traj = sample_trajectory(build_path(case.path), build_law(case), case.profile.cycle_time, case.sampling.rate)
    sims = {nl: simulate_cycle(case.robot.to_core(), traj, payload=case.payload, gravity=case.gravity,
                               hold_time=case.simulation.hold_time, nonlinear=nl) for nl in (False, True)}
    lin = sims[False]
    rep = replay(case.robot.to_core(), lin.t, lin.q_a, lin.qd_a, X_pick=lin.X_desired[0],
                 X_place=lin.X_desired[lin.i_f], payload=case.payload, gravity=case.gravity, n_elements=4)
    out = {}
    for nl, res in sims.items():
        sim = {f"sim/{k}": getattr(res, k) for k in ("tau", "X_actual", "A_actual", "A_desired", "X_desired", "X_static")}
        out[nl] = compare(sim, rep, res.i_f)
    print(f"\n{run}: " + "; ".join(f"{'nonlinear' if nl else 'linearised'}: peak torque "
                                   f"{np.round(100 * np.array(c['rel_peak_torque']), 2)} %, residual "
                                   f"{100 * c['rel_residual_vibration']:+.2f} %" for nl, c in out.items()))
    nl = out[True]
    assert max(abs(v) for v in nl["rel_peak_torque"]) < 0.05 and abs(nl["rel_residual_vibration"]) < 0.10
    li = out[False]
    assert abs(li["rel_residual_vibration"]) < 0.10
    if run == "set2-trap8":
        # regression value: the linearised model's known excess at the right motor (docs/convergence.md: the gyroscopic
        # terms it drops, its 3 proximal modes, the FE's axially flexible proximal links); the
        # nonlinear model roughly halves it
        assert abs(li["rel_peak_torque"][0]) < 0.05 and 0.03 < li["rel_peak_torque"][1] < 0.06
        assert abs(nl["rel_peak_torque"][1]) < 0.7 * abs(li["rel_peak_torque"][1])
    else:
        assert max(abs(v) for v in li["rel_peak_torque"]) < 0.05


def test_compare_uses_the_simulate_metric_definitions():
    """``compare`` of a run against itself: fe_ == amm_ == simulate's own metrics (docs/metrics.md)."""
    from adeptsim.dynamics.simulate import simulate_cycle
    from adeptsim.fe.replay import FEReplay
    from adeptsim.binding import build_law, build_path
    from adeptsim.stages.fecheck_stage import compare
    from adeptsim.trajectory import sample_trajectory

    case = load_case(CASES / "set1.yaml", ["profile.cycle_time=0.12", "simulation.hold_time=0.03",
                                           "sampling.rate=10000.0", "profile.law=trapezoid"])
    traj = sample_trajectory(build_path(case.path), build_law(case), case.profile.cycle_time, case.sampling.rate)
    res = simulate_cycle(case.robot.to_core(), traj, payload=case.payload, gravity=case.gravity,
                         hold_time=case.simulation.hold_time)
    sim = {f"sim/{k}": getattr(res, k) for k in ("tau", "X_actual", "A_actual", "A_desired", "X_desired", "X_static")}
    rep = FEReplay(t=res.t, tau=res.tau, X=res.X_actual, V=res.V_actual, A=res.A_actual, X_static=res.X_static,
                   X_start=res.X_actual[0], n_elements=1, dt=1e-4)
    out = compare(sim, rep, res.i_f)
    m = res.metrics
    np.testing.assert_allclose(out["amm_peak_torque_nm"], m["max_torque_nm"], rtol=1e-12)
    assert out["amm_residual_vibration_m"] == pytest.approx(m["residual_vibration_m"], rel=1e-12)
    assert out["amm_hold_max_deviation_m"] == pytest.approx(m["residual_position_m"], rel=1e-12)
    assert out["amm_rms_accel_error_m_s2"] == pytest.approx(m["rms_accel_error_m_s2"], rel=1e-12)
    assert out["fe_peak_torque_nm"] == out["amm_peak_torque_nm"] and out["rel_residual_vibration"] == 0.0
