"""The AMM without and with distal bending against the Exudyn FE model (issue 14).

For sets 1 and 2 with the 7th-degree law and the 1/8 trapezoid, the cycle is simulated with
``robot.distal.bending_modes`` 0 (the thesis's model) and 2, and the actuated angles q_a(t)
(the same for both: the rigid inverse kinematics of the desired trajectory) are replayed once
in the FE model (:func:`adeptsim.fe.replay.replay`).  The comparison uses the metrics of
``adeptsim fecheck`` (:func:`adeptsim.stages.fecheck_stage.compare`).  With ``--convergence``
set 1 / poly7 is also replayed with 2, 4 and 8 elements per link and with half the step.

Writes ``<out>/fe_check.json`` and ``<out>/histories_<case>.npz`` (for the report's figure).
Run: ``.venv/bin/python bench/bench_fecheck.py [--out outputs/fe_check] [--elements 4] [--convergence]``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CASES = ROOT / "cases" / "thesis"
RUNS = {
    "set1-poly7": ("set1", []),
    "set1-trap8": ("set1", ["profile.law=trapezoid", "profile.accel_fraction=0.125"]),
    "set2-poly7": ("set2", []),
    "set2-trap8": ("set2", ["profile.law=trapezoid", "profile.accel_fraction=0.125"]),
}


class _Sim(dict):
    """A simulate result seen through the artefact's dataset names (what ``compare`` reads)."""

    def __init__(self, res):
        super().__init__({f"sim/{k}": getattr(res, k) for k in
                          ("t", "q_a", "qd_a", "tau", "X_actual", "A_actual", "A_desired", "X_desired", "X_static")})
        self.attrs = {"i_f": res.i_f}


def _simulate(name, overrides):
    from adeptsim.dynamics.simulate import simulate_cycle
    from adeptsim.spec import load_case
    from adeptsim.stages.common import build_law, build_path
    from adeptsim.trajectory import sample_trajectory

    case = load_case(CASES / f"{name}.yaml", overrides)
    traj = sample_trajectory(build_path(case.path), build_law(case), case.profile.cycle_time, case.sampling.rate)
    sim = case.simulation
    res = simulate_cycle(case.robot.to_core(), traj, payload=case.payload, gravity=case.gravity,
                         settle_time=sim.settle_time, damping_ratio=sim.damping_ratio, settle_band=sim.settle_band)
    return case, res


def _replay(case, res, n_elements, dt=None):
    from adeptsim.fe.replay import replay

    t0 = time.perf_counter()
    rep = replay(case.robot.to_core(), res.t, res.q_a, res.qd_a, X_pick=res.X_desired[0],
                 X_place=res.X_desired[res.i_f], payload=case.payload, gravity=case.gravity,
                 n_elements=n_elements, dt=dt)
    return rep, time.perf_counter() - t0


def main(argv=None) -> int:
    from adeptsim.stages.fecheck_stage import compare

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "outputs" / "fe_check")
    ap.add_argument("--elements", type=int, default=4)
    ap.add_argument("--convergence", action="store_true")
    ap.add_argument("--only", nargs="*", default=None, help="run names (default: all)")
    a = ap.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    results = {"n_elements": a.elements, "runs": {}, "convergence": {}}
    for run, (name, extra) in RUNS.items():
        if a.only and run not in a.only:
            continue
        per = {}
        case0, res0 = _simulate(name, extra + ["robot.distal.bending_modes=0"])
        case2, res2 = _simulate(name, extra + ["robot.distal.bending_modes=2"])
        assert np.array_equal(res0.q_a, res2.q_a)        # the imposed motion does not depend on the model
        rep, secs = _replay(case2, res2, a.elements)
        for nb, res in ((0, res0), (2, res2)):
            per[f"bending_{nb}"] = compare(_Sim(res), rep, res.i_f)
        per["fe_seconds"] = secs
        per["dt_s"] = rep.dt
        results["runs"][run] = per
        np.savez_compressed(a.out / f"histories_{run}.npz", t=res2.t, i_f=res2.i_f, fe_tau=rep.tau, fe_X=rep.X,
                            amm0_tau=res0.tau, amm0_X=res0.X_actual, amm2_tau=res2.tau, amm2_X=res2.X_actual,
                            X_desired=res2.X_desired, fe_X_static=rep.X_static, amm0_X_static=res0.X_static,
                            amm2_X_static=res2.X_static)
        r0, r2 = per["bending_0"], per["bending_2"]
        print(f"{run}: peak torque rel (AMM/FE - 1) b0 {r0['rel_peak_torque']}, b2 {r2['rel_peak_torque']}; "
              f"residual vibration rel b0 {r0['rel_residual_vibration']}, b2 {r2['rel_residual_vibration']} "
              f"[FE {secs:.0f} s]", file=sys.stderr)
        (a.out / "fe_check.json").write_text(json.dumps(results, indent=1))
    if a.convergence:
        case2, res2 = _simulate("set1", ["robot.distal.bending_modes=2"])
        for ne, dt in ((2, None), (4, None), (8, None), (4, "half")):
            h = None if dt is None else float(np.median(np.diff(np.unique(res2.t)))) / 2
            rep, secs = _replay(case2, res2, ne, h)
            c = compare(_Sim(res2), rep, res2.i_f)
            results["convergence"][f"{ne}el-{'dt/2' if dt else 'dt'}"] = {
                "fe_peak_torque_nm": c["fe_peak_torque_nm"], "fe_residual_vibration_m": c["fe_residual_vibration_m"],
                "fe_rms_accel_error_m_s2": c["fe_rms_accel_error_m_s2"], "dt_s": rep.dt, "seconds": secs}
            print(f"convergence {ne} el dt {rep.dt:.3g}: {results['convergence']}", file=sys.stderr)
            (a.out / "fe_check.json").write_text(json.dumps(results, indent=1))
    (a.out / "fe_check.json").write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
