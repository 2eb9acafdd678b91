"""Time the first three natural frequencies on a 200 x 200 workspace grid (figures 2.10-2.12).

Run: ``.venv/bin/python bench/bench_modal.py [--payload KG] [--repeat N]``.
Prints the grid, the number of reachable points and the best wall time of ``--repeat`` runs.
The grid covers the upper half of the workspace's bounding box; unreachable points are
skipped (NaN) by ``frequencies(..., unreachable="nan")``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from adeptsim.model import modal
from adeptsim.robot import Robot


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--payload", type=float, default=0.0, help="tool mass [kg]")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--size", type=int, default=200, help="grid points per axis")
    args = ap.parse_args()

    robot = Robot()
    reach = robot.proximal.length + robot.distal.length
    xs = np.linspace(-(reach - robot.base_offset), reach - robot.base_offset, args.size)
    ys = np.linspace(0.0, reach, args.size)
    XX, YY = np.meshgrid(xs, ys)
    X = np.column_stack([XX.ravel(), YY.ravel()])
    n_ok = int(modal.reachable(robot, X).sum())
    modal.frequencies(robot, X[:10], n=3, unreachable="nan")  # warm-up (mechanism cache)

    times = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        f = modal.frequencies(robot, X, payload=args.payload, n=3, unreachable="nan")
        times.append(time.perf_counter() - t0)
    print(f"grid {args.size} x {args.size} = {len(X)} points, x in [{xs[0]:.3f}, {xs[-1]:.3f}] m, "
          f"y in [0, {ys[-1]:.3f}] m, {n_ok} reachable")
    print(f"first three frequencies, tool mass {args.payload} kg: "
          f"best of {args.repeat} = {min(times):.3f} s ({min(times) / max(n_ok, 1) * 1e6:.1f} us/point)")
    print("f1, f2, f3 range [Hz]: " + ", ".join(
        f"{np.nanmin(f[:, i]):.1f}-{np.nanmax(f[:, i]):.1f}" for i in range(3)))


if __name__ == "__main__":
    main()
