"""Benchmark of ``adeptsim optimize`` (docs/studies.md, docs/benchmarks.md).

1. ``cases/optimize/adept_6kg.yaml`` (objective total_time, 300 trials): the best design must
   be at least 15 % faster than the thesis's best trajectory of that case (7th-degree law on
   the Lamé path, t_f = 0.43 s, inside the band at t_f), within the torque limit, and
   ``adeptsim simulate best.yaml --json`` must reproduce its numbers to the digit.
   With one job (the default) the same seed gives the same trials, so the numbers the documentation's
   optimisation table shows are reproduced run after run; they are printed.
2. The same problem with two objectives (total_time, max_torque; NSGA-II): the Pareto front
   must dominate each of the thesis's twelve trajectories of the case.
3. ``--only elastic``: ``cases/optimize/adept_6kg_elastic.yaml`` (the blend searched, the
   elastic_optimal law solved in each trial, 40 trials), always with one job: the best
   feasible total time must be at most that of the study's start trial (elastic_optimal on
   the case's own path), within the torque limit and settled, and ``adeptsim simulate
   best.yaml --json`` must reproduce it to the digit.  (Not run without ``--only``.)

    python bench/bench_optimize.py [--trials N] [--jobs 1] [--only single|pareto|elastic] [--out DIR]

Writes ``DIR/<study>/`` (the usual optimize outputs) and ``DIR/bench_optimize[_ONLY].json``; prints
a summary and exits 1 if a criterion fails.  Timings depend on the machine's load (printed).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
CASE = REPO / "cases" / "optimize" / "adept_6kg.yaml"
ELASTIC_CASE = REPO / "cases" / "optimize" / "adept_6kg_elastic.yaml"
THESIS_BEST_TOTAL = 0.43  # [s] the thesis trajectory's t_f; it is inside the band at t_f (checked below)


def machine() -> str:
    """CPU model, core count and load average: what the wall times were measured on."""
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = ", ".join(f"{v:.2f}" for v in os.getloadavg()) if hasattr(os, "getloadavg") else "?"
    return f"{model}, {os.cpu_count()} cores, load average {load}"


def study(overrides: list[str], out: Path, jobs: int, case_file: Path = CASE) -> tuple[dict, float]:
    from adeptsim.spec import load_case
    from adeptsim.study.optimize_run import run

    case = load_case(case_file, overrides)
    t0 = time.monotonic()
    last = [0.0]

    def progress(done, total, best):
        now = time.monotonic()
        if now - last[0] > 30 or done == total:
            last[0] = now
            print(f"  {out.name}: {done}/{total} trials, best {best}, {now - t0:.0f} s", file=sys.stderr, flush=True)

    from adeptsim.plot.optimize_figures import draw_all

    summary = run(case, out, jobs=jobs, figures=True, progress=progress, draw=draw_all)
    return summary, time.monotonic() - t0


def simulate_json(case_file: Path) -> dict:
    """``adeptsim simulate CASE --json``, run in the case's folder (its artefacts land there)."""
    exe = Path(sys.executable).with_name("adeptsim")
    res = subprocess.run([str(exe), "simulate", str(Path(case_file).resolve()), "--json"], capture_output=True,
                         text=True, check=True, cwd=Path(case_file).parent)
    return json.loads(res.stdout.strip().splitlines()[-1])


def reproduction(best: dict, sim: dict, hold_time: float) -> dict:
    """Checks that ``adeptsim simulate best.yaml --json`` gives the study's numbers to the digit."""
    m = best["metrics"]
    t_s = sim["settling_time_s"]
    t_f = sim.get("cycle_time_s", m["cycle_time"])  # the law's own t_f (elastic_optimal) or the case's
    total = t_f + (t_s if t_s is not None else hold_time)
    return {"simulate best.yaml: same t_f": t_f == m["cycle_time"],
            "simulate best.yaml: same total time": total == m["total_time"],
            "simulate best.yaml: same peak torque": max(sim["max_torque_nm"]) == m["max_torque"],
            "simulate best.yaml: same residual vibration": sim["residual_vibration_m"] == m["residual_vibration"]}


def table(best: dict, s: dict, wall: float) -> list[str]:
    """The numbers of the optimisation table of docs/benchmarks.md, one per line."""
    p, m = best["params"], best["metrics"]
    kind = p.get("path.blend.type", "(base)")
    blend = f"{kind}, d = {1e3 * p['path.blend.d']:.4g} mm" if "path.blend.d" in p else kind
    if "path.blend.e" in p:
        blend += f", e = {1e3 * p['path.blend.e']:.4g} mm"
    if "path.blend.degree" in p:
        blend += f", degree {p['path.blend.degree']:.4g}"
    settle = m["settling_time"]
    return [f"  blend: {blend}",
            f"  law: {p.get('profile.law', '(base)')}, t_f {m['cycle_time']:.6g} s",
            f"  settling into the band: {'not settled' if settle != settle else f'{settle:.4g} s'}",
            f"  total time: {m['total_time']:.6g} s",
            f"  peak torque left, right: {m['max_torque_left']:.4f}, {m['max_torque_right']:.4f} N m",
            f"  residual vibration: {1e6 * m['residual_vibration']:.4g} um",
            f"  trial {best['trial']} of {s['n_trials']}, {s['n_feasible']} feasible; wall time {wall:.0f} s "
            f"({wall / max(1, s['n_trials']):.1f} s per trial)",
            f"  machine: {machine()}"]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=None,
                    help="trials of each study [default: 300; --only elastic: the case's, 40]")
    ap.add_argument("--jobs", type=int, default=1,
                    help="processes per study [default 1: the same seed gives the same result; "
                         "--only elastic always runs one]")
    ap.add_argument("--only", choices=("single", "pareto", "elastic"))
    ap.add_argument("--out", type=Path, default=REPO / "outputs" / "bench_optimize")
    args = ap.parse_args()
    trials = 300 if args.trials is None else args.trials
    report: dict = {"trials": trials, "jobs": args.jobs, "machine": machine()}
    ok = True
    if args.only in (None, "single"):
        out = args.out / "total_time"
        s, wall = study([f"optimize.trials={trials}"], out, args.jobs)
        best = s["best"]
        ref = next(r for r in s["references"] if r["label"] == "lame poly7")
        sim = simulate_json(out / "best.yaml")
        gain = 1.0 - best["metrics"]["total_time"] / THESIS_BEST_TOTAL
        checks = {
            "thesis trajectory settled at t_f (total time 0.43 s)": ref["total_time_s"] == THESIS_BEST_TOTAL,
            ">= 15 % faster than 0.43 s": gain >= 0.15,
            **reproduction(best, sim, 0.2),
            "peak torque <= 63 N m": max(sim["max_torque_nm"]) <= 63.0,
        }
        report["single"] = {"wall_s": wall, "n_trials": s["n_trials"], "n_feasible": s["n_feasible"],
                            "best": best, "gain": gain, "thesis_lame_poly7": ref, "checks": checks}
        print(f"total_time study ({args.jobs} job{'s' if args.jobs > 1 else ''}): {s['n_trials']} trials "
              f"({s['n_feasible']} feasible) in {wall:.0f} s; best {best['metrics']['total_time']:.4f} s "
              f"({100 * gain:.1f} % below 0.43 s), torque {best['metrics']['max_torque']:.2f} N m; "
              f"params {best['params']}")
        print("\n".join(table(best, s, wall)))
        print(f"  thesis lame poly7: total {ref['total_time_s']:.4g} s, torque {ref['max_torque_nm']:.2f} N m")
        for k, v in checks.items():
            print(f"  [{'ok' if v else 'FAIL'}] {k}")
        ok &= all(checks.values())
    if args.only == "elastic":
        ok &= elastic(args, report)
    if args.only in (None, "pareto"):
        out = args.out / "pareto"
        s, wall = study([f"optimize.trials={trials}", "optimize.objectives=[total_time, max_torque]",
                         "name=adept_6kg_pareto"], out, args.jobs)
        dom = {r["label"]: r["dominated"] for r in s["references"]}
        report["pareto"] = {"wall_s": wall, "n_trials": s["n_trials"], "n_feasible": s["n_feasible"],
                            "front_size": len(s["pareto"]), "references": s["references"]}
        print(f"(total_time, max_torque) study: {s['n_trials']} trials ({s['n_feasible']} feasible) in {wall:.0f} s; "
              f"front of {len(s['pareto'])} designs dominates {sum(dom.values())} of {len(dom)} thesis trajectories")
        for r in s["references"]:
            print(f"  [{'ok' if r['dominated'] else 'FAIL'}] {r['label']}: total {r['total_time_s']:.4f} s, "
                  f"torque {r['max_torque_nm']:.2f} N m")
        ok &= all(dom.values())
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / f"bench_optimize{'_' + args.only if args.only else ''}.json").write_text(json.dumps(report, indent=2) + "\n")
    return 0 if ok else 1


def elastic(args, report: dict) -> bool:
    """Study 3 (module doc), with one job."""
    from adeptsim.spec import load_case

    out = args.out / "elastic"
    over = [] if args.trials is None else [f"optimize.trials={args.trials}"]
    case = load_case(ELASTIC_CASE, over)
    s, wall = study(over, out, 1, ELASTIC_CASE)
    best, start = s["best"], s.get("start")
    lim = case.optimize.constraints.max_torque_nm
    sim = simulate_json(out / "best.yaml") if best is not None else None
    start_total = start["metrics"].get("total_time") if start and start["state"] == "COMPLETE" else None
    checks = {
        "a feasible design": best is not None,
        "the start trial (elastic_optimal on the case's path) finished feasible": bool(start and start["feasible"]),
        "best total time <= the start trial's": (best is not None and start_total is not None
                                                 and best["metrics"]["total_time"] <= start_total),
        f"peak torque <= {lim:g} N m": sim is not None and max(sim["max_torque_nm"]) <= lim,
        "settled": sim is not None and sim["settling_time_s"] is not None,
        **(reproduction(best, sim, case.simulation.hold_time) if sim is not None else {}),
    }
    report["elastic"] = {"wall_s": wall, "n_trials": s["n_trials"], "n_feasible": s["n_feasible"],
                         "n_pruned": s["n_pruned"], "best": best, "start": start, "checks": checks}
    print(f"elastic_optimal study (1 job): {s['n_trials']} trials ({s['n_feasible']} feasible, "
          f"{s['n_pruned']} pruned) in {wall:.0f} s")
    if start is not None:
        sm = start["metrics"]
        print(f"  start trial {start['trial']} (elastic_optimal on the case's path): "
              + (f"total {sm['total_time']:.6g} s, t_f {sm['cycle_time']:.6g} s, torque "
                 f"{sm['max_torque_left']:.4f}, {sm['max_torque_right']:.4f} N m"
                 if start["state"] == "COMPLETE" else f"{start['state']}: {start['reason']}"))
    if best is not None:
        gain = 1.0 - best["metrics"]["total_time"] / start_total if start_total else float("nan")
        print(f"  best: {best['metrics']['total_time']:.6g} s ({100 * gain:.2f} % below the start trial, "
              f"{100 * (1 - best['metrics']['total_time'] / THESIS_BEST_TOTAL):.1f} % below 0.43 s); "
              f"params {best['params']}")
        print("\n".join(table(best, s, wall)))
    for k, v in checks.items():
        print(f"  [{'ok' if v else 'FAIL'}] {k}")
    return all(checks.values())


if __name__ == "__main__":
    sys.exit(main())
