"""Time the simulation of one thesis cycle and of the 48 cells of simulation sets 1-4.

Run: ``.venv/bin/python bench/bench_simulate.py [--repeat N] [--skip-matrix]``.

* one case: simulation set 2 (6 kg, t_f = 0.43 s, Lamé, 7th-degree law) plus the default 0.2 s
  settle window, at the default (converged) step: best wall time of ``--repeat`` calls of
  :func:`adeptsim.dynamics.simulate.simulate_cycle`, which includes the rigid inverse
  kinematics, the static equilibrium, the time integration and the elastic end-effector
  motion; the sampling of the desired trajectory is timed separately;
* the matrix: every simulation of sets 1-4, one after the other in this process, trajectory
  sampling included: 3 paths x 4 laws for sets 1-3 and the 2 extended blends x 4 laws of
  set 4 (Table 4.12's other two columns are set 2's runs), 44 runs -- the runs behind the
  thesis's 48 table cells of Tables 4.4, 4.8, 4.10 and 4.12 counted as 12 per set.

Prints the number of time steps, the step and the wall times.
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

import numpy as np

from adeptsim.dynamics.simulate import simulate_cycle
from adeptsim.report.reproduce import LAWS, PATHS
from adeptsim.spec import load_case
from adeptsim.stages.common import build_law, build_path
from adeptsim.trajectory import sample_trajectory

CASES = Path(__file__).resolve().parents[1] / "cases" / "thesis"


def _prepare(name: str, overrides: list[str]):
    case = load_case(CASES / f"{name}.yaml", overrides)
    traj = sample_trajectory(build_path(case.path), build_law(case), case.profile.cycle_time, case.sampling.rate)
    return case, traj


def _simulate(case, traj):
    return simulate_cycle(case.robot.to_core(), traj, payload=case.payload, gravity=case.gravity,
                          settle_time=case.simulation.settle_time, damping_ratio=case.simulation.damping_ratio,
                          settle_band=case.simulation.settle_band)


def matrix() -> list[tuple[str, list[str]]]:
    cells = []
    for s, paths in (("set1", ("lame", "clothoid", "polar")), ("set2", ("lame", "clothoid", "polar")),
                     ("set3", ("lame", "clothoid", "polar")), ("set4", ("lame_ext", "clothoid_ext"))):
        for p in paths:
            for sets in LAWS.values():
                cells.append((s, PATHS[p] + sets))
    return cells


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--skip-matrix", action="store_true", help="time the single case only")
    args = ap.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, python {platform.python_version()}, "
          f"numpy {np.__version__}")

    t0 = time.perf_counter()
    case, traj = _prepare("set2", [])
    t_prep = time.perf_counter() - t0
    _simulate(*_prepare("set1", []))                     # warm-up (imports, caches)
    times = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        res = _simulate(case, traj)
        times.append(time.perf_counter() - t0)
    m = res.metrics
    print(f"one case (set 2, t_f = {case.profile.cycle_time} s + {res.settle_time:.2f} s settle): "
          f"{m['n_steps']} steps of {m['dt_s'] * 1e6:.0f} us; simulate_cycle best of {args.repeat}: "
          f"{min(times):.3f} s (trajectory sampling {t_prep:.3f} s)")
    if args.skip_matrix:
        return
    cells = matrix()
    t0 = time.perf_counter()
    steps = 0
    for name, overrides in cells:
        steps += _simulate(*_prepare(name, overrides)).metrics["n_steps"]
    wall = time.perf_counter() - t0
    print(f"all simulations of sets 1-4: {len(cells)} runs, {steps} steps in all, {wall:.1f} s")


if __name__ == "__main__":
    main()
