"""Benchmark of `adeptsim sweep` on Dask, measured as ratios in one run.

Speed: a sweep of payload x cycle time x motion law on set 2 (10 x 10 x 2 = 200 simulate
cases) evaluated from an empty output root each time, in each round in this order:
  1. in-process, case after case, through adeptsim.study.evaluate (write=True, as a
     sweep's case), in a new Python process: the reference.  A worker is a
     new process too, and a new process pays the kernel's first touch of every page its heap
     grows to (about 1 s of system time over these 200 cases); a process that has run the
     cases before has that heap already, so the reference is timed in a fresh one, from
     before its imports of adeptsim's stages to its last case (a worker's start-up, which the
     1-worker time includes, has the same imports);
  2. on a local Dask cluster of 1 worker;
  3. the reference again: the 1-worker time is compared with the mean of the two, which
     cancels a steady drift of the machine's speed over the round (this shared host's speed
     drifts by 10-30 % within minutes; the ratio of the two references is printed);
  4. on a local Dask cluster of 2 workers;
  5. the reference in two new processes at once, each over half of the cases (contiguous
     halves of the cases ordered by their upstream, as a sweep orders them): what this
     machine's two cores give without Dask, the floor of the 2-worker time (two busy cores
     here run each process 10-15 % slower than one busy core does).
Targets: t(2 workers) <= 0.6 t(1 worker), and the per-case time with 1 worker within 15 % of
the in-process reference's (the cluster's start-up and stop included; printed without them
too, and the CPU times).  --repeat N runs the rounds N times and prints each round's ratios
and their medians.

Memory: a 1000-case sweep of the modal stage (payload x proximal diameter) and of the ik
stage (cycle time x payload) on 2 workers: one row per case in sweep.csv and sweep.h5, and
the peak resident memory of the client and of the largest worker, and the disk the case
folders take (their files are hard links to the store).

    .venv/bin/python bench/bench_sweep.py            # both (long: the full 200-case sweep)
    .venv/bin/python bench/bench_sweep.py --quick    # 12 simulate cases, 100-case memory sweeps
    .venv/bin/python bench/bench_sweep.py --speed-only / --memory-only
    .venv/bin/python bench/bench_sweep.py --speed-only --grid 5 4      # 40 simulate cases
    .venv/bin/python bench/bench_sweep.py --speed-only --repeat 3      # three rounds, medians
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

REPO = Path(__file__).resolve().parents[1]
SET2 = REPO / "cases" / "thesis" / "set2.yaml"


def _sweep_file(folder: Path, name: str, data: dict) -> Path:
    p = folder / f"{name}.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def _cpu_children() -> float:
    t = os.times()
    return t.children_user + t.children_system


def _drop(root: Path, keep: bool) -> None:
    """Remove a measured run's artefacts (about 4 MB a simulate case: 200 cases x 4 runs a
    round would fill a small disk over a few rounds), unless ``--keep``."""
    if not keep:
        shutil.rmtree(root, ignore_errors=True)


def speed(folder: Path, n_payload: int, n_tf: int, repeat: int = 1, keep: bool = False) -> None:
    """In-process, 1 worker, in-process again, 2 workers, two in-process halves at once on the
    same cases, ``repeat`` times;
    ratios of each round (measured in one run) and their medians.  CPU times (``time.process_time`` of this process,
    the reaped workers' CPU from ``os.times``) are printed too: they do not count the time a
    process waits for a core that other jobs hold, so they show per-case overhead on a loaded
    machine, which wall times do not."""
    from adeptsim.study.sweep import run_sweep
    from adeptsim.study.sweep import read_sweep as load_sweep
    from adeptsim.study.sweep_table import read_rows

    grid = {"payload": [round(float(v), 3) for v in np.linspace(0.1, 6.0, n_payload)],
            "profile.cycle_time": [round(float(v), 3) for v in np.linspace(0.3, 0.55, n_tf)],
            "profile.law": ["poly7", "bangbang"]}
    sweep = load_sweep(_sweep_file(folder, "speed", {"base": str(SET2), "stage": "simulate", "grid": grid}))
    n = len(sweep.cases)
    print(f"speed: {n} simulate cases (payload x cycle time x law on set 2), {repeat} round(s); "
          f"load average at start {os.getloadavg()[0]:.2f}")
    rounds = []
    for k in range(repeat):
        r, refs = {}, []

        def reference(tag: str) -> None:
            fresh = _reference(sweep.source, folder / f"root-{tag}-{k}")
            _drop(folder / f"root-{tag}-{k}", keep)
            refs.append(fresh)
            print(f"  round {k + 1}: in-process   {fresh['wall']:7.1f} s ({fresh['wall'] / n:.3f} s per case, "
                  f"CPU {fresh['cpu']:.1f} s; a new process)" if tag == "ref-a" else
                  f"    in-process again {fresh['wall']:7.1f} s ({fresh['wall'] / n:.3f} s per case, CPU {fresh['cpu']:.1f} s)")

        reference("ref-a")
        ref = {int(i): v for i, v in refs[0]["max_deflection_m"].items()}
        for w in (1, 2):
            t0, c0, ch0 = time.perf_counter(), time.process_time(), _cpu_children()
            s = run_sweep(sweep, folder / f"table-{w}-{k}", workers=w, out_root=folder / f"root-{w}-{k}", resume=False)
            t_w = time.perf_counter() - t0
            cpu_client, cpu_workers = time.process_time() - c0, _cpu_children() - ch0
            rows = read_rows(folder / f"table-{w}-{k}" / "sweep.csv")
            same = len(rows) == n and all(row["max_deflection_m"] == ref[row["case"]] for row in rows)
            body = t_w - s.startup_s - s.teardown_s
            print(f"    {w} worker{'s' if w > 1 else ' '}:      {t_w:7.1f} s ({t_w / n:.3f} s per case; start-up "
                  f"{s.startup_s:.1f} s, stop {s.teardown_s:.1f} s, between {body:.1f} s; CPU workers "
                  f"{cpu_workers:.1f} s, client {cpu_client:.1f} s; {s.done - s.failed} ok, {s.failed} failed; "
                  f"metrics equal to in-process: {same})")
            r[w], r[f"body{w}"], r[f"cpu{w}"] = t_w, body, cpu_workers
            _drop(folder / f"root-{w}-{k}", keep)
            if w == 1:
                reference("ref-b")
        assert all(float(v) == ref[int(i)] for i, v in refs[1]["max_deflection_m"].items())
        pair = _reference(sweep.source, folder / f"root-pair-{k}", parts=2)
        _drop(folder / f"root-pair-{k}", keep)
        assert {int(i): v for i, v in pair["max_deflection_m"].items()} == ref
        print(f"    in-process, two halves at once {pair['wall']:5.1f} s (two new processes, one per core, "
              f"CPU {pair['cpu']:.1f} s)")
        r["in"] = 0.5 * (refs[0]["wall"] + refs[1]["wall"])
        r["cpu_in"] = 0.5 * (refs[0]["cpu"] + refs[1]["cpu"])
        r["load"] = os.getloadavg()[0]
        r["pair"] = pair["wall"] / r["in"]
        print(f"    ratios: 2/1 workers {r[2] / r[1]:.3f} (this machine's floor, two halves at once / "
              f"in-process: {r['pair']:.3f}); 1 worker / in-process (the mean of the two) {r[1] / r['in']:.3f} "
              f"(without start-up and stop {r['body1'] / r['in']:.3f}; CPU of the worker / in-process "
              f"{r['cpu1'] / r['cpu_in']:.3f}); drift: second reference / first {refs[1]['wall'] / refs[0]['wall']:.3f}; "
              f"load average {r['load']:.2f}")
        rounds.append(r)
    r21 = float(np.median([r[2] / r[1] for r in rounds]))
    r1in = float(np.median([r[1] / r["in"] for r in rounds]))
    label = "median of the rounds" if repeat > 1 else "measured in one run"
    floor = float(np.median([r["pair"] for r in rounds]))
    print(f"  ratio t(2 workers) / t(1 worker)      = {r21:.3f}   (target <= 0.60: {'met' if r21 <= 0.6 else 'NOT met'}; {label}; "
          f"the machine's floor, two in-process halves at once / one process: {floor:.3f})")
    print(f"  ratio per case 1 worker / in-process  = {r1in:.3f}   (target <= 1.15: {'met' if r1in <= 1.15 else 'NOT met'}; "
          f"start-up included; {label})")


def _reference(sweep_path: Path, out_root: Path, parts: int = 1) -> dict:
    """The in-process reference, in a new Python process (see the module docstring); with
    ``parts`` > 1, that many processes at once, each over its share of the cases (the time is
    until the last one ends, as a sweep's is)."""
    import json
    import subprocess
    import sys

    procs = [subprocess.Popen([sys.executable, __file__, "--reference", str(sweep_path), str(out_root),
                               f"{k}/{parts}"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for k in range(parts)]
    outs = [p.communicate() for p in procs]
    for p, (_, err) in zip(procs, outs):
        if p.returncode != 0:
            raise RuntimeError(f"the in-process reference failed (exit {p.returncode}):\n{err[-3000:]}")
    res = [json.loads(out.splitlines()[-1]) for out, _ in outs]
    if parts == 1:
        return res[0]
    # each timed from before its imports, as one reference is (the processes start together)
    return {"wall": max(r["wall"] for r in res), "cpu": sum(r["cpu"] for r in res),
            "max_deflection_m": {k: v for r in res for k, v in r["max_deflection_m"].items()}}


def reference_loop(sweep_path: Path, out_root: Path, part: str = "0/1") -> None:
    """Body of ``--reference``: the stages imported (as a worker's preload does), then the
    cases of the sweep evaluated in this process (share ``k/n``: the k-th of n contiguous
    slices of the cases ordered by their upstream, as a sweep orders them); prints wall and
    CPU time (both from before the imports) and the metrics."""
    import json

    t0, c0 = time.perf_counter(), time.process_time()
    from adeptsim.study.evaluate import evaluate
    from adeptsim.study.sweep import by_upstream, check_case
    from adeptsim.study.sweep_cluster import preload
    from adeptsim.study.sweep import read_sweep as load_sweep

    sweep = load_sweep(sweep_path)
    preload(sweep.stage)
    k, n = (int(v) for v in part.split("/"))
    cases = list(sweep.cases)
    if n > 1:
        cases = by_upstream(cases, {c.index: check_case(sweep, c)[1] for c in cases})
        cases = cases[k * len(cases) // n:(k + 1) * len(cases) // n]
    ref = {}
    for c in cases:
        r = evaluate(sweep.base_data, overrides=list(c.overrides), stage=sweep.stage, write=True,
                     out_root=out_root)
        ref[c.index] = r["max_deflection_m"]
    print(json.dumps({"wall": time.perf_counter() - t0, "cpu": time.process_time() - c0, "max_deflection_m": ref}))


def _disk_bytes(root: Path) -> int:
    """Bytes of the distinct files under ``root`` (a hard link counted once, as du does)."""
    seen, total = set(), 0
    for p in root.rglob("*"):
        st = p.lstat()
        if p.is_file() and (st.st_dev, st.st_ino) not in seen:
            seen.add((st.st_dev, st.st_ino))
            total += st.st_blocks * 512
    return total


def memory(folder: Path, n_cases: int, stages: list[str]) -> None:
    from adeptsim.study.sweep import run_sweep
    from adeptsim.study.sweep import read_sweep as load_sweep
    from adeptsim.study.sweep_table import read_h5, read_rows

    b = 25 if n_cases % 25 == 0 else int(np.sqrt(n_cases))  # 1000 = 40 x 25, 100 = 4 x 25
    a = n_cases // b
    sweeps = {
        "modal": {"base": str(SET2), "stage": "modal",
                  "grid": {"payload": [round(float(v), 4) for v in np.linspace(0.0, 8.0, a)],
                           "robot.proximal.diameter": [round(float(v), 5) for v in np.linspace(0.025, 0.045, b)]}},
        "ik": {"base": str(SET2), "stage": "ik",
               "grid": {"profile.cycle_time": [round(float(v), 4) for v in np.linspace(0.3, 0.6, b)],
                        "payload": [round(float(v), 4) for v in np.linspace(0.1, 6.0, a)]}},
    }
    for stage, data in ((k, v) for k, v in sweeps.items() if k in stages):
        sweep = load_sweep(_sweep_file(folder, f"mem-{stage}", data))
        t0 = time.perf_counter()
        s = run_sweep(sweep, folder / f"mem-{stage}", workers=2, out_root=folder / f"mem-root-{stage}")
        dt = time.perf_counter() - t0
        rows = read_rows(folder / f"mem-{stage}" / "sweep.csv")
        cols, h5 = read_h5(folder / f"mem-{stage}" / "sweep.h5")
        one_each = sorted(r["case"] for r in rows) == list(range(len(sweep.cases))) == list(h5["case"])
        disk_mb = _disk_bytes(folder / f"mem-root-{stage}") / 2**20
        client_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        worker_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
        print(f"memory: {len(sweep.cases)} {stage} cases on 2 workers in {dt:.1f} s: {len(rows)} rows in "
              f"sweep.csv, {len(h5['case'])} in sweep.h5, one row per case: {one_each}; {s.failed} failed; "
              f"peak RSS client {client_mb:.0f} MB, largest worker {worker_mb:.0f} MB; artefacts on disk "
              f"{disk_mb:.0f} MB ({disk_mb / len(sweep.cases) * 1024:.0f} kB per case)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="12 simulate cases and 100-case memory sweeps")
    ap.add_argument("--speed-only", action="store_true")
    ap.add_argument("--memory-only", action="store_true")
    ap.add_argument("--grid", nargs=2, type=int, metavar=("N_PAYLOAD", "N_CYCLE_TIME"),
                    help="size of the speed sweep (x 2 laws) instead of 10 x 10")
    ap.add_argument("--memory-cases", type=int, default=None, help="cases of each memory sweep (default 1000)")
    ap.add_argument("--memory-stages", nargs="+", default=["modal", "ik"], choices=["modal", "ik"])
    ap.add_argument("--repeat", type=int, default=1, help="rounds of the speed comparison (ratios per round and their median)")
    ap.add_argument("--keep", action="store_true", help="keep the scratch folder")
    ap.add_argument("--reference", nargs=3, metavar=("SWEEP", "OUT_ROOT", "K/N"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.reference:
        return reference_loop(Path(args.reference[0]), Path(args.reference[1]), args.reference[2])
    folder = Path(tempfile.mkdtemp(prefix="bench-sweep-"))
    try:
        if not args.memory_only:
            speed(folder, *(args.grid or ((3, 2) if args.quick else (10, 10))), repeat=args.repeat, keep=args.keep)
        if not args.speed_only:
            memory(folder, args.memory_cases or (100 if args.quick else 1000), args.memory_stages)
    finally:
        if args.keep:
            print(f"scratch folder: {folder}")
        else:
            shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    main()
