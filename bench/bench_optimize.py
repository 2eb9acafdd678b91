"""Acceptance benchmark of ``adeptsim optimize`` (README "Optimisation").

1. ``cases/optimize/adept_6kg.yaml`` (objective total_time, 300 trials): the best design must
   be at least 15 % faster than the thesis's best trajectory of that case (7th-degree law on
   the Lamé path, t_f = 0.43 s, inside the band at t_f), within the torque limit, and
   ``adeptsim simulate best.yaml --json`` must reproduce its numbers to the digit.
2. The same problem with two objectives (total_time, max_torque; NSGA-II): the Pareto front
   must dominate each of the thesis's twelve trajectories of the case.

    python bench/bench_optimize.py [--trials 300] [--jobs 1] [--only single|pareto] [--out DIR]

Writes ``DIR/<study>/`` (the usual optimize outputs) and ``DIR/bench_optimize[_ONLY].json``; prints
a summary and exits 1 if a criterion fails.  Timings depend on the machine's load.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
CASE = REPO / "cases" / "optimize" / "adept_6kg.yaml"
THESIS_BEST_TOTAL = 0.43  # [s] the thesis trajectory's t_f; it is inside the band at t_f (checked below)


def study(overrides: list[str], out: Path, jobs: int) -> tuple[dict, float]:
    from adeptsim.spec import load_case
    from adeptsim.study.optimize_run import run

    case = load_case(CASE, overrides)
    t0 = time.monotonic()
    last = [0.0]

    def progress(done, total, best):
        now = time.monotonic()
        if now - last[0] > 30 or done == total:
            last[0] = now
            print(f"  {out.name}: {done}/{total} trials, best {best}, {now - t0:.0f} s", file=sys.stderr, flush=True)

    summary = run(case, out, jobs=jobs, figures=True, progress=progress)
    return summary, time.monotonic() - t0


def simulate_json(case_file: Path) -> dict:
    exe = Path(sys.executable).with_name("adeptsim")
    res = subprocess.run([str(exe), "simulate", str(case_file), "--json"], capture_output=True, text=True, check=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=300)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--only", choices=("single", "pareto"))
    ap.add_argument("--out", type=Path, default=REPO / "outputs" / "bench_optimize")
    args = ap.parse_args()
    report: dict = {"trials": args.trials, "jobs": args.jobs}
    ok = True
    if args.only in (None, "single"):
        out = args.out / "total_time"
        s, wall = study([f"optimize.trials={args.trials}"], out, args.jobs)
        best = s["best"]
        ref = next(r for r in s["references"] if r["label"] == "lame poly7")
        sim = simulate_json(out / "best.yaml")
        t_s = sim["settling_time_s"]
        total = best["metrics"]["cycle_time"] + t_s if t_s is not None else None
        gain = 1.0 - best["metrics"]["total_time"] / THESIS_BEST_TOTAL
        checks = {
            "thesis trajectory settled at t_f (total time 0.43 s)": ref["total_time_s"] == THESIS_BEST_TOTAL,
            ">= 15 % faster than 0.43 s": gain >= 0.15,
            "simulate best.yaml: same total time": total == best["metrics"]["total_time"],
            "simulate best.yaml: same peak torque": max(sim["max_torque_nm"]) == best["metrics"]["max_torque"],
            "peak torque <= 63 N m": max(sim["max_torque_nm"]) <= 63.0,
        }
        report["single"] = {"wall_s": wall, "n_trials": s["n_trials"], "n_feasible": s["n_feasible"],
                            "best": best, "gain": gain, "thesis_lame_poly7": ref, "checks": checks}
        print(f"total_time study: {s['n_trials']} trials ({s['n_feasible']} feasible) in {wall:.0f} s; best "
              f"{best['metrics']['total_time']:.4f} s ({100 * gain:.1f} % below 0.43 s), torque "
              f"{best['metrics']['max_torque']:.2f} N m; params {best['params']}")
        for k, v in checks.items():
            print(f"  [{'ok' if v else 'FAIL'}] {k}")
        ok &= all(checks.values())
    if args.only in (None, "pareto"):
        out = args.out / "pareto"
        s, wall = study([f"optimize.trials={args.trials}", "optimize.objectives=[total_time, max_torque]",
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


if __name__ == "__main__":
    sys.exit(main())
