"""The ``elastic_optimal`` law: solve time, IPOPT iterations and what the full model says.

Each run builds the law of a case (:func:`adeptsim.binding.build_law`: the optimal
control problem solved by IPOPT, then judged by the full elastic simulation, re-solved if the
full model's peak torque misses the limit) and prints, per run:

* the wall time of the whole design (TOPP-RA's rigid bound, the model table, the solves and
  the full simulations) and of IPOPT alone, the IPOPT iterations and the number of solves;
* the design time as a multiple of one full simulation of the law, timed in the same run
  (the floor: a design judges its law at least once);
* ``t_f`` against the rigid bound (TOPP-RA's ``time_optimal`` at the same limits);
* the peak elastic torque of the full ``simulate`` against the limit, the residual vibration
  and the settling time into ``simulation.settle_band``.

``--fecheck`` replays the acceptance design in the finite-element model (``adeptsim
fecheck``, 8 elements per link): its peak torque against the elastic model's and whether the
FE model's end effector is inside the band too.  ``--weights`` solves the acceptance case at
several ``profile.vibration_weight`` values and replays each in the FE model: the trade-off
between cycle time and robustness to what the linearised model leaves out.

``--cases`` adds cases the acceptance case does not name: other payloads, limits, damping
ratios and blends (``VARIANTS``) and prints, for each, the ratio ``t_f / rigid bound`` and
the torque ratio, with the checks (total time within 12 % of the bound, peak within 1 % of
the limit, settled at ``t_f``).  The machine is printed with the times.

Run: ``.venv/bin/python bench/bench_elastic_optimal.py [--cases] [--fecheck] [--weights] [--json FILE]``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from bench_optimize import machine  # noqa: E402  (CPU, cores and load: one helper for the benches)

ROOT = Path(__file__).resolve().parents[1]
BASE = ROOT / "cases" / "optimize" / "adept_6kg.yaml"
LAW = ["profile.law=elastic_optimal"]
#: name -> overrides of ``adept_6kg.yaml`` (besides the law).
VARIANTS = {
    "2kg-40Nm": ["payload=2.0", "robot.motors.max_torque=[40.0, 40.0]"],
    "0.1kg-15Nm": ["payload=0.1", "robot.motors.max_torque=[15.0, 15.0]"],
    "6kg-undamped": ["simulation.damping_ratio=0.0"],
    "6kg-5%-50Nm": ["simulation.damping_ratio=0.05", "robot.motors.max_torque=[50.0, 50.0]"],
    "clothoid": ["path.blend.type=clothoid", "path.blend.d=0.02", "path.blend.e=0.02"],
    "polar": ["path.blend.type=polar", "path.blend.d=0.025", "path.blend.e=0.025"],
    "wide-lame": ["path.blend.e=0.15", "path.blend.degree=2.5"],
    "3kg-10um": ["payload=3.0", "simulation.settle_band=1.0e-5", "robot.motors.max_torque=[50.0, 70.0]"],
}


def run(overrides: list[str]) -> dict:
    from adeptsim import binding
    from adeptsim.spec import load_case

    case = load_case(BASE, LAW + overrides)
    path = binding.build_path(case.path)
    start = time.perf_counter()
    law = binding.build_law(case, path)
    wall = time.perf_counter() - start
    t_sim = time.perf_counter()
    res = binding.simulate(case, binding.sample(case, path, law))
    sim_s = time.perf_counter() - t_sim
    m = res.metrics
    d = law.design
    limit = np.asarray(d["max_torque_limit_nm"])
    peak = np.asarray(m["max_torque_nm"])
    settling = m["settling_time_s"]
    total = law.duration + (settling if settling is not None else np.inf)
    return {
        "t_f_s": law.duration, "rigid_bound_s": d["rigid_bound_s"], "total_time_s": total,
        "time_ratio": total / d["rigid_bound_s"], "max_torque_nm": peak.tolist(), "limit_nm": limit.tolist(),
        "torque_ratio": float(np.max(peak / limit)), "residual_vibration_m": m["residual_vibration_m"],
        "settling_time_s": settling, "design_wall_s": wall, "simulate_s": sim_s, "ipopt_s": d["solve_time_s"],
        "ipopt_iterations": d["solver_iterations"], "solves": d["solves"], "status": d["solver_status"],
    }


def fecheck(overrides: list[str], elements: int = 8) -> dict:
    """``adeptsim fecheck`` of the design (the CLI in a scratch folder: path, profile, ik and
    simulate are computed there too)."""
    exe = Path(sys.executable).with_name("adeptsim")
    sets = [a for o in LAW + overrides for a in ("--set", o)]
    with tempfile.TemporaryDirectory() as tmp:
        res = subprocess.run([str(exe), "fecheck", str(BASE), *sets, "--elements", str(elements), "--json"],
                             cwd=tmp, capture_output=True, text=True, check=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def _fe_line(name: str, fe: dict, band: float) -> str:
    fe_peak, amm_peak = fe["fe_peak_torque_nm"], fe["amm_peak_torque_nm"]
    gap = max(abs(f / a - 1.0) for f, a in zip(fe_peak, amm_peak))
    res = fe["fe_residual_vibration_m"]
    return (f"{name:14s} FE peak {fe_peak[0]:.2f}, {fe_peak[1]:.2f} N m against the elastic model's {amm_peak[0]:.2f}, "
            f"{amm_peak[1]:.2f} (largest gap {gap * 100:.1f} %); FE residual {res * 1e6:.1f} um "
            f"({'inside' if res <= band else 'outside'} the {band * 1e6:g} um band)")


def _line(name: str, r: dict) -> str:
    settled = "settled at t_f" if r["settling_time_s"] == 0.0 else f"settling {r['settling_time_s']}"
    return (f"{name:14s} t_f {r['t_f_s']:.4f} s (rigid bound {r['rigid_bound_s']:.4f} s, x{r['time_ratio']:.3f})  "
            f"peak {r['max_torque_nm'][0]:.2f}, {r['max_torque_nm'][1]:.2f} N m of {r['limit_nm'][0]:g}, "
            f"{r['limit_nm'][1]:g} (x{r['torque_ratio']:.4f})  residual {r['residual_vibration_m'] * 1e6:.2f} um, "
            f"{settled}  | design {r['design_wall_s']:.1f} s, IPOPT {r['ipopt_s']:.1f} s, "
            f"{r['ipopt_iterations']} iterations, {r['solves']} solve(s), "
            f"{r['design_wall_s'] / r['simulate_s']:.0f} x one full simulation of the law ({r['simulate_s']:.2f} s)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", action="store_true", help="also the cases of VARIANTS")
    ap.add_argument("--fecheck", action="store_true", help="replay the acceptance design in the FE model")
    ap.add_argument("--weights", action="store_true", help="the vibration-weight trade-off, with FE replays")
    ap.add_argument("--json", type=Path, help="write the results as JSON")
    args = ap.parse_args(argv)
    print(f"machine: {machine()}", flush=True)
    out = {"machine": machine(), "runs": {}}
    r = run([])
    out["runs"]["adept_6kg"] = r
    print(_line("adept_6kg", r), flush=True)
    ok = r["total_time_s"] <= 0.255 and max(r["max_torque_nm"]) <= 63.0 and r["settling_time_s"] == 0.0
    print(f"  acceptance (total <= 0.255 s, peak <= 63.0 N m, settled at t_f): {'met' if ok else 'NOT met'}; "
          f"solve {'<=' if r['design_wall_s'] <= 60 else '>'} 60 s", flush=True)
    band = 2e-5
    if args.fecheck:
        fe = fecheck([])
        out["runs"]["adept_6kg"]["fecheck"] = fe
        print(_fe_line("  FE check", fe, band), flush=True)
    if args.weights:
        for w in (0.0, 0.05, 0.1, 0.15, 0.2, 0.5):
            ov = [f"profile.vibration_weight={w}"]
            r = run(ov)
            r["fecheck"] = fe = fecheck(ov)
            out["runs"][f"weight {w:g}"] = r
            print(_line(f"weight {w:g}", r), flush=True)
            print(_fe_line("", fe, band), flush=True)
    if args.cases:
        for name, ov in VARIANTS.items():
            r = run(ov)
            out["runs"][name] = r
            good = (r["time_ratio"] <= 1.12 and 0.99 <= r["torque_ratio"] <= 1.0 and r["settling_time_s"] == 0.0)
            print(_line(name, r) + ("" if good else "   <- check NOT met"), flush=True)
    if args.json:
        args.json.write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
