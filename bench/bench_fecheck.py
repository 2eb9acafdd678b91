"""The AMM without and with distal bending against the Exudyn FE model.

For sets 1 and 2 with the 7th-degree law and the 1/8 trapezoid, the cycle is simulated with
``robot.distal.n_bending_modes`` 0 (the thesis's model) and 2, in the default linearised
formulation and (with 2 distal bending modes) in the nonlinear one (``simulate
--nonlinear``), and the actuated angles q_a(t) (the same for all: the rigid inverse
kinematics of the desired trajectory) are replayed once in the FE model
(:func:`adeptsim.fe.replay.replay`).  The comparison uses the metrics of ``adeptsim fecheck``
(:func:`adeptsim.stages.fecheck_stage.compare`).

* ``--convergence``: the FE replay of set 1 / poly7 and of set 2 / 1/8 trapezoid (the case
  with the largest AMM-FE gap) with 2, 4 and 8 elements per link and with 1/2 and 1/4 of the
  step;
* ``--diagnose``: at set 2 / 1/8 trapezoid, the AMM's convergence (proximal bending, distal
  axial and distal bending modes; its time step) in both formulations, against the FE model
  at half the step, physical and with the proximal links made axially rigid as the AMM's
  (``proximal_axial_factor`` 100): which of the two models is not converged or not solving the
  same problem;
* ``--points``: the first four frequencies of ``modal --frequencies 4`` with 2 distal bending
  modes against ``fecheck --point`` at the six points of Table 2.3 (no tool mass).

Writes ``<out>/fe_check.json`` (with the timings) and ``<out>/histories_<case>.npz``, its own
record; the report's section "The model against finite elements" is rendered from the
``fecheck --replay`` artefacts of the same comparison that ``adeptsim reproduce``
runs (:func:`adeptsim.study.reproduce.fecheck_runs`), not from this output.
Run: ``.venv/bin/python bench/bench_fecheck.py [--out outputs/fe_check] [--elements 4]
[--convergence] [--diagnose] [--points] [--only RUN ...]``; the four replays take 2-4 minutes,
``--convergence`` about 10 and ``--diagnose`` about 5 more on one core.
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
#: The AMM variants of the main table: JSON key -> (distal bending modes, nonlinear).
MODELS = {"bending_0": (0, False), "bending_2": (2, False), "bending_2_nonlinear": (2, True)}
#: AMM variants of ``--diagnose``: (proximal modes, distal axial modes, distal bending modes, dt factor).
AMM_DIAGNOSE = ((3, 3, 2, 1.0), (3, 3, 2, 0.5), (3, 3, 2, 0.25), (5, 3, 2, 1.0), (8, 3, 2, 1.0), (3, 8, 2, 1.0),
                (3, 3, 4, 1.0), (8, 8, 4, 1.0))
#: Proximal axial stiffness factor that stands for the AMM's axially rigid proximal links (fe/model.py).
RIGID_AXIAL = 100.0


class _Sim(dict):
    """A simulate result seen through the artefact's dataset names (what ``compare`` reads)."""

    def __init__(self, res):
        super().__init__({f"sim/{k}": getattr(res, k) for k in
                          ("t", "q_a", "qd_a", "tau", "X_actual", "A_actual", "A_desired", "X_desired", "X_static")})
        self.attrs = {"i_f": res.i_f}


def _simulate(name, overrides, *, nonlinear=False, dt=None):
    from adeptsim.dynamics.simulate import simulate_cycle
    from adeptsim.spec import load_case
    from adeptsim.binding import build_law, build_path
    from adeptsim.trajectory import sample_trajectory

    case = load_case(CASES / f"{name}.yaml", overrides)
    traj = sample_trajectory(build_path(case.path), build_law(case), case.profile.cycle_time, case.sampling.rate)
    sim = case.simulation
    res = simulate_cycle(case.robot.to_core(), traj, payload=case.payload, gravity=case.gravity,
                         hold_time=sim.hold_time, damping_ratio=sim.damping_ratio, settle_band=sim.settle_band,
                         nonlinear=nonlinear, dt=dt)
    return case, res


def _replay(case, res, n_elements, dt=None, proximal_axial_factor=1.0):
    from adeptsim.fe.replay import replay

    t0 = time.perf_counter()
    rep = replay(case.robot.to_core(), res.t, res.q_a, res.qd_a, X_pick=res.X_desired[0],
                 X_place=res.X_desired[res.i_f], payload=case.payload, gravity=case.gravity,
                 n_elements=n_elements, dt=dt, proximal_axial_factor=proximal_axial_factor)
    return rep, time.perf_counter() - t0


def _step(res) -> float:
    return float(np.median(np.diff(np.unique(res.t))))


def _own_metrics(t, tau, X, X_static, i_f) -> dict:
    """Peak torque per motor over the record and residual vibration over the hold (docs/metrics.md)."""
    return {"peak_torque_nm": [float(v) for v in np.max(np.abs(tau), axis=0)],
            "residual_vibration_m": float(np.max(np.linalg.norm(X[i_f + 1:] - X_static, axis=1)))}


def _rel(a: dict, b: dict) -> dict:
    return {"rel_peak_torque": [x / y - 1 for x, y in zip(a["peak_torque_nm"], b["peak_torque_nm"])],
            "rel_residual_vibration": a["residual_vibration_m"] / b["residual_vibration_m"] - 1}


def _save(a, results):
    (a.out / "fe_check.json").write_text(json.dumps(results, indent=1))


def run_main(a, results):
    from adeptsim.stages.fecheck_stage import compare

    for run, (name, extra) in RUNS.items():
        if a.only and run not in a.only:
            continue
        per, sims = {}, {}
        for key, (nb, nl) in MODELS.items():
            t0 = time.process_time()
            case, sims[key] = _simulate(name, extra + [f"robot.distal.n_bending_modes={nb}"], nonlinear=nl)
            per[f"{key}_amm_cpu_s"] = time.process_time() - t0
            if key == "bending_2":
                case2 = case
        q_a = sims["bending_0"].q_a
        assert all(np.array_equal(r.q_a, q_a) for r in sims.values())   # the imposed motion is the model's input
        rep, secs = _replay(case2, sims["bending_2"], a.elements)
        for key, res in sims.items():
            per[key] = compare(_Sim(res), rep, res.i_f)
        per["fe_seconds"] = secs
        per["dt_s"] = rep.dt
        results["runs"][run] = per
        hist = dict(t=rep.t, i_f=sims["bending_2"].i_f, fe_tau=rep.tau, fe_X=rep.X,
                    X_desired=sims["bending_2"].X_desired, fe_X_static=rep.X_static)
        for key, tag in (("bending_0", "amm0"), ("bending_2", "amm2"), ("bending_2_nonlinear", "amm2nl")):
            hist[f"{tag}_tau"], hist[f"{tag}_X"] = sims[key].tau, sims[key].X_actual
            hist[f"{tag}_X_static"] = sims[key].X_static
        np.savez_compressed(a.out / f"histories_{run}.npz", **hist)
        print(f"{run}: peak torque rel (AMM/FE - 1) " + "; ".join(
            f"{k} {np.round(100 * np.array(per[k]['rel_peak_torque']), 2)} %, residual "
            f"{100 * per[k]['rel_residual_vibration']:+.2f} %" for k in MODELS) + f" [FE {secs:.0f} s]", file=sys.stderr)
        _save(a, results)


def run_convergence(a, results):
    for run in ("set1-poly7", "set2-trap8"):
        name, extra = RUNS[run]
        case, res = _simulate(name, extra + ["robot.distal.n_bending_modes=2"])
        h0 = _step(res)
        conv = results["convergence"].setdefault(run, {})
        for ne, f in ((2, 1), (4, 1), (8, 1), (4, 2), (4, 4)):
            rep, secs = _replay(case, res, ne, h0 / f)
            m = _own_metrics(rep.t, rep.tau, rep.X, rep.X_static, res.i_f)
            A_des = res.A_desired[:res.i_f + 1]
            m["rms_accel_error_m_s2"] = float(np.sqrt(np.mean(np.sum((rep.A[:res.i_f + 1] - A_des) ** 2, axis=1))))
            conv[f"{ne}el-dt/{f}"] = {"fe_" + k: v for k, v in m.items()} | {"dt_s": rep.dt, "seconds": secs}
            print(f"convergence {run} {ne} el dt {rep.dt:.3g}: {conv[f'{ne}el-dt/{f}']}", file=sys.stderr)
            _save(a, results)


def run_diagnose(a, results):
    """Set 2 / 1/8 trapezoid: which model is not converged or not solving the same problem."""
    run = "set2-trap8"
    name, extra = RUNS[run]
    case, res = _simulate(name, extra + ["robot.distal.n_bending_modes=2"])
    h0 = _step(res)
    fe = {}
    for label, factor in (("FE", 1.0), ("FE, proximal links axially rigid", RIGID_AXIAL)):
        rep, secs = _replay(case, res, a.elements, h0 / 2, proximal_axial_factor=factor)
        fe[label] = _own_metrics(rep.t, rep.tau, rep.X, rep.X_static, res.i_f) | {
            "proximal_axial_factor": factor, "dt_s": rep.dt, "n_elements": a.elements, "seconds": secs}
        print(f"diagnose {label}: {fe[label]}", file=sys.stderr)
    rows = []
    for p, na, nb, f in AMM_DIAGNOSE:
        for nl in (False, True):
            if nl and f != 1.0:
                continue
            t0 = time.process_time()
            _, r = _simulate(name, extra + [f"robot.proximal.n_modes={p}", f"robot.distal.n_modes={na}",
                                            f"robot.distal.n_bending_modes={nb}"], nonlinear=nl, dt=h0 * f)
            m = _own_metrics(r.t, r.tau, r.X_actual, r.X_static, r.i_f)
            row = {"proximal_modes": p, "distal_axial_modes": na, "distal_bending_modes": nb, "dt_s": h0 * f,
                   "formulation": "nonlinear" if nl else "linearised", "amm": m, "cpu_s": time.process_time() - t0}
            row["vs"] = {label: _rel(m, v) for label, v in fe.items()}
            rows.append(row)
            print(f"diagnose AMM {p}/{na}/{nb} dt {h0 * f:.3g} {row['formulation']}: "
                  + "; ".join(f"{k}: {np.round(100 * np.array(v['rel_peak_torque']), 2)} %, residual "
                              f"{100 * v['rel_residual_vibration']:+.2f} %" for k, v in row["vs"].items()),
                  file=sys.stderr)
    results["diagnosis"] = {"run": run, "fe": fe, "amm": rows}
    _save(a, results)


def run_points(a, results):
    """``modal --frequencies 4`` against ``fecheck --point`` at the Table 2.3 points (tool mass 0)."""
    from adeptsim.reference import load as load_reference
    from adeptsim.spec import load_case
    from adeptsim.stages.fecheck_stage import run_fecheck
    from adeptsim.stages.modal_stage import run_modal

    pts = [list(map(float, p)) for p in load_reference()["table_2_3"]["points"]]
    case = load_case(CASES / "ch2.yaml", ["robot.distal.n_bending_modes=2"])
    amm = np.asarray(run_modal(case, {}, points=pts, payload=0.0, n_modes=4).json["frequencies_hz"])
    fe = run_fecheck(case, {}, points=pts, payload=0.0, n_elements=8).json["points"]
    f_fe = np.array([r["fe_frequencies_hz"][:4] for r in fe])
    rel = amm / f_fe - 1
    results["points"] = {"points": pts, "amm_frequencies_hz": amm.tolist(), "fe_frequencies_hz": f_fe.tolist(),
                         "fe_modes": [r["fe_modes"][:4] for r in fe], "rel_diff": rel.tolist(),
                         "max_abs_rel_diff": float(np.max(np.abs(rel))), "n_elements": 8}
    print("modal --frequencies 4 (2 distal bending modes) against fecheck --point (8 elements/link), tool mass 0",
          file=sys.stderr)
    for X, fa, ff, r in zip(pts, amm, f_fe, rel):
        print(f"  ({X[0]:g}, {X[1]:g}) m: " + ", ".join(f"{x:.1f}/{y:.1f} Hz ({100 * z:+.2f} %)"
                                                      for x, y, z in zip(fa, ff, r)), file=sys.stderr)
    _save(a, results)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "outputs" / "fe_check")
    ap.add_argument("--elements", type=int, default=4)
    ap.add_argument("--convergence", action="store_true")
    ap.add_argument("--diagnose", action="store_true")
    ap.add_argument("--points", action="store_true")
    ap.add_argument("--no-runs", action="store_true", help="skip the four replays (keep those in fe_check.json)")
    ap.add_argument("--only", nargs="*", default=None, help="run names (default: all)")
    a = ap.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    old = a.out / "fe_check.json"
    results = json.loads(old.read_text()) if a.no_runs and old.exists() else {}
    results.update({"n_elements": a.elements})
    for k in ("runs", "convergence"):
        results.setdefault(k, {})
    if not a.no_runs:
        run_main(a, results)
    if a.convergence:
        results["convergence"] = {}
        run_convergence(a, results)
    if a.diagnose:
        run_diagnose(a, results)
    if a.points:
        run_points(a, results)
    _save(a, results)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
