"""Speed of the simulation engine, stated as ratios measured in one run (machines differ).

Run: ``.venv/bin/python bench/bench_simulate.py [--repeat N] [--skip-matrix] [--skip-commands]``.

Printed, each measured in this run:

1. **Per step.**  The cost of one :func:`adeptsim.dynamics.simulate.simulate_cycle` of thesis
   set 2 (6 kg, t_f = 0.43 s, Lamé, 7th-degree law, 0.2 s hold: 12 600 Newmark steps of 50 us)
   per time step, against one 12 x 12 ``numpy.linalg.solve`` call in a Python loop (the
   floor of a step written in numpy), and their ratio (target: at most 0.5).  Best of
   ``--repeat``; ``simulate_cycle`` includes the rigid inverse kinematics, the static
   equilibrium, the elastic coordinates, the torques, the elastic end-effector motion and the
   metrics (PSD included).  Also the ``--nonlinear`` model and the direct model (``--direct``)
   against the default, as ratios.
   **Closed loop** (``--closed-loop-only`` runs this part alone): :func:`adeptsim.control.track`
   of the same cycle (PD of 30 Hz sampled at the simulation rate, so the controller acts in
   every step; elastic feedforward; rotor 0.01 kg m^2; the perfect-controller run given, so
   that only the closed loop is timed: feedforward, gains, the compiled direct model with the
   controller inside the step, the elastic end-effector motion, the metrics) against one
   ``simulate_cycle`` (target: at most 2) and against the inverse model alone
   (:func:`~adeptsim.dynamics.idm.inverse_dynamics`), interleaved, best of ``--repeat``.
2. **The 44 runs of sets 1-4** (the runs behind the 48 cells of Tables 4.4/4.8/4.10/4.12),
   sequentially in this process, trajectory sampling included.
3. **Whole commands.**  ``adeptsim --help`` against ``python -c "import typer"`` (target: at
   most 1.5 times); ``adeptsim simulate cases/thesis/set2.yaml`` in a fresh temporary folder
   (path, profile and ik run as upstream stages) against the import floor ``python -c
   "import numpy, scipy.linalg, h5py, pydantic, typer"`` plus 1.5 times the in-process
   compute of the same four stages (``adeptsim.study.evaluate`` with ``write=True`` into
   another temporary folder, warm process).  Best of ``--repeat`` each.
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from adeptsim.study.reproduce import LAWS as _LAWS
from adeptsim.study.reproduce import PATHS

REPO = Path(__file__).resolve().parents[1]
CASES = REPO / "cases" / "thesis"
LAWS = tuple(_LAWS.values())


def _prepare(name: str, overrides: list[str]):
    from adeptsim import binding
    from adeptsim.spec import load_case

    case = load_case(CASES / f"{name}.yaml", overrides)
    path = binding.build_path(case.path)
    return case, binding.sample(case, path, binding.build_law(case, path))


def _simulate(case, traj, **kw):
    from adeptsim import binding

    return binding.simulate(case, traj, **kw)


def matrix() -> list[tuple[str, list[str]]]:
    cells = []
    for s, paths in (("set1", ("lame", "clothoid", "polar")), ("set2", ("lame", "clothoid", "polar")),
                     ("set3", ("lame", "clothoid", "polar")), ("set4", ("lame_ext", "clothoid_ext"))):
        for p in paths:
            for law in LAWS:
                cells.append((s, PATHS[p] + law))
    return cells


def _best(fn, repeat: int) -> float:
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return min(out)


def _solve_loop(n: int) -> float:
    rng = np.random.default_rng(0)
    A = rng.standard_normal((12, 12)) + 12.0 * np.eye(12)
    b = rng.standard_normal(12)
    solve = np.linalg.solve
    t0 = time.perf_counter()
    for _ in range(n):
        solve(A, b)
    return (time.perf_counter() - t0) / n


def _command(args: list[str], cwd: Path) -> float:
    t0 = time.perf_counter()
    subprocess.run(args, cwd=cwd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def per_step(repeat: int) -> None:
    from adeptsim.dynamics import closed_loop, integrators

    case, traj = _prepare("set2", [])
    _simulate(*_prepare("set1", []))                       # warm-up
    res = _simulate(case, traj)
    n = res.metrics["n_steps"]
    # interleaved, so that both are measured in the same moments of a machine whose speed
    # drifts (a shared host): each round times one simulation and one solve loop
    rounds = []
    for _ in range(repeat):
        rounds.append((_best(lambda: _simulate(case, traj), 1), _solve_loop(n)))
    t_sim = min(r[0] for r in rounds)
    t_solve = min(r[1] for r in rounds)
    per_round = sorted(r[0] / n / r[1] for r in rounds)
    step = t_sim / n
    print(f"engine: closed loop {closed_loop.ENGINE}, Newmark recurrence {integrators.ENGINE}")
    print(f"set 2: {n} steps of {res.metrics['dt_s'] * 1e6:.0f} us; simulate_cycle {t_sim * 1e3:.1f} ms "
          f"= {step * 1e6:.2f} us per step")
    print(f"one 12 x 12 numpy.linalg.solve in a Python loop: {t_solve * 1e6:.2f} us")
    print(f"RATIO per-step cost / solve call: {step / t_solve:.3f}   (target <= 0.5; best of each; "
          f"per round {per_round[0]:.3f}-{per_round[-1]:.3f}, median {per_round[len(per_round) // 2]:.3f})")
    t_nl = _best(lambda: _simulate(case, traj, nonlinear=True), max(1, repeat // 2))
    print(f"--nonlinear: {t_nl * 1e3:.0f} ms = {t_nl / t_sim:.1f} x the linearised model")
    from adeptsim.dynamics.ddm import direct_dynamics

    t_d = _best(lambda: direct_dynamics(case.robot.to_core(), res.t, res.tau, res.initial_state(),
                                        payload=case.payload, gravity=case.gravity), 1)
    print(f"--direct (direct model on the IDM torques): {t_d:.2f} s = {t_d / t_sim:.0f} x one simulate_cycle")


def closed_loop(repeat: int) -> None:
    from adeptsim.control import ServoLoop, make_controller, track
    from adeptsim.dynamics import idm
    from adeptsim.dynamics.simulate import rigid_motion
    from adeptsim.model import mechanism as mm

    case, traj = _prepare("set2", [])
    res = _simulate(case, traj)
    n = res.metrics["n_steps"]
    robot = case.robot.to_core()
    mech = mm.build_mechanism(robot)
    rig = rigid_motion(robot, res.t, res.X_desired, res.V_desired, res.A_desired)
    ctl = make_controller("pd", bandwidth_hz=30.0)
    loop = ServoLoop(rate_hz=1.0 / res.metrics["dt_s"], rotor_inertia=(0.01, 0.01))
    sim = case.simulation

    def run_track():
        return track(robot, traj, ctl, loop, payload=case.payload, gravity=case.gravity,
                     hold_time=sim.hold_time, damping_ratio=sim.damping_ratio, settle_band=sim.settle_band,
                     reference=res, feedforward="elastic")

    def run_idm():
        idm.inverse_dynamics(mech, res.t, rig["q_a"], rig["qd_a"], rig["qdd_a"], rig["q_p"], payload=case.payload,
                             gravity=case.gravity, q_e0=res.q_e[0])

    r = run_track()                                        # warm-up (and the run's numbers)
    rounds = [(_best(lambda: _simulate(case, traj), 1), _best(run_idm, 1), _best(run_track, 1))
              for _ in range(repeat)]
    t_sim, t_idm, t_cl = (min(x[i] for x in rounds) for i in range(3))
    per = sorted(x[2] / x[0] for x in rounds)
    print(f"closed loop, set 2 ({n} steps, PD 30 Hz sampled every step, {r.info['mean_sweeps']:.2f} sweeps per "
          f"step, {'stable' if r.stable else 'UNSTABLE'}): {t_cl * 1e3:.1f} ms = {t_cl / n * 1e6:.2f} us per step")
    print(f"RATIO closed loop / simulate_cycle ({t_sim * 1e3:.1f} ms): {t_cl / t_sim:.2f}   (target <= 2; per round "
          f"{per[0]:.2f}-{per[-1]:.2f}); against the inverse model alone ({t_idm * 1e3:.1f} ms): {t_cl / t_idm:.2f}")


def all_runs() -> None:
    cells = matrix()
    t0 = time.perf_counter()
    steps = sum(_simulate(*_prepare(name, ov)).metrics["n_steps"] for name, ov in cells)
    wall = time.perf_counter() - t0
    solve = _solve_loop(20_000)
    print(f"sets 1-4: {len(cells)} runs, {steps} steps, {wall:.2f} s "
          f"({wall / steps * 1e6:.2f} us per step = {wall / steps / solve:.3f} solve calls)")


def _fresh_bytecode() -> int:
    """Compile adeptsim's stale byte code first, as an install does: a source file edited since
    the install would otherwise be compiled again by every command (and never cached where
    PYTHONDONTWRITEBYTECODE is set), which is not what a user's installed copy does."""
    import compileall

    import adeptsim

    return int(not compileall.compile_dir(Path(adeptsim.__file__).parent, quiet=1))


def commands(repeat: int) -> None:
    exe = Path(sys.executable).with_name("adeptsim")
    py = sys.executable
    if _fresh_bytecode():
        print("warning: adeptsim's byte code could not be compiled; the command times include compiling")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        t_typer = min(_command([py, "-c", "import typer"], tmp) for _ in range(repeat))
        t_help = min(_command([str(exe), "--help"], tmp) for _ in range(repeat))
        print(f"adeptsim --help {t_help:.3f} s, python -c 'import typer' {t_typer:.3f} s: "
              f"RATIO {t_help / t_typer:.2f}   (target <= 1.5)")
        t_floor = min(_command([py, "-c", "import numpy, scipy.linalg, h5py, pydantic, typer"], tmp)
                      for _ in range(repeat))
        shutil.copytree(REPO / "cases", tmp / "cases")

        def fresh_cmd() -> float:
            shutil.rmtree(tmp / "outputs", ignore_errors=True)
            return _command([str(exe), "simulate", "cases/thesis/set2.yaml", "--json"], tmp)

        t_cmd = min(fresh_cmd() for _ in range(repeat))
        from adeptsim.study.evaluate import clear_cache, evaluate

        def inproc() -> None:
            clear_cache()                                   # the upstream stages are computed too
            with tempfile.TemporaryDirectory() as out:
                evaluate(tmp / "cases" / "thesis" / "set2.yaml", stage="simulate", write=True, out_root=out)

        inproc()                                            # warm process
        t_in = _best(inproc, repeat)
        allowed = t_floor + 1.5 * t_in
        print(f"adeptsim simulate set2 (fresh upstream) {t_cmd:.3f} s; import floor {t_floor:.3f} s, in-process "
              f"compute {t_in:.3f} s: floor + 1.5 x compute = {allowed:.3f} s: RATIO command / allowance "
              f"{t_cmd / allowed:.2f}   (target <= 1)")
        # where the rest goes: the imports the command needs beyond the floor.  `import pydantic`
        # and `import typer` are lazy (the floor loads neither pydantic's model machinery nor
        # typer's pydantic-based parameter conversion, which every command uses)
        libs = "import numpy, scipy.linalg, h5py, typer, typer._adapters, yaml; from pydantic import BaseModel"
        t_libs = min(_command([py, "-c", libs], tmp) for _ in range(repeat))
        t_mods = min(_command([py, "-c", libs + "; import adeptsim.cli, adeptsim.pipeline, adeptsim.spec, "
                               "adeptsim.stages.simulate_stage, adeptsim.stages.profile_stage, "
                               "adeptsim.stages.path_stage, adeptsim.stages.ik_stage"], tmp) for _ in range(repeat))
        print(f"  of the command: the libraries as the command uses them (pydantic models, typer's conversion, yaml) "
              f"{t_libs:.3f} s (floor + {t_libs - t_floor:.3f} s); with adeptsim's modules {t_mods:.3f} s "
              f"(+ {t_mods - t_libs:.3f} s); the rest {t_cmd - t_mods:.3f} s = compute {t_in:.3f} s + "
              f"{t_cmd - t_mods - t_in:.3f} s (first calls, validation, files)")
        print(f"  against the floor of those libraries as the command loads them: command / (library floor + 1.5 x "
              f"compute) = {t_cmd / (t_libs + 1.5 * t_in):.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--skip-matrix", action="store_true")
    ap.add_argument("--skip-commands", action="store_true")
    ap.add_argument("--closed-loop-only", action="store_true")
    args = ap.parse_args()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"python {platform.python_version()}, numpy {np.__version__}, load average {load:.1f}")
    if args.closed_loop_only:
        closed_loop(args.repeat)
        return
    per_step(args.repeat)
    closed_loop(args.repeat)
    if not args.skip_matrix:
        all_runs()
    if not args.skip_commands:
        commands(args.repeat)


if __name__ == "__main__":
    main()
