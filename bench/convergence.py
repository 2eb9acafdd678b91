"""Convergence of the Table 2.3 frequencies with the number of assumed modes per link.

Run: ``.venv/bin/python bench/convergence.py > /tmp/conv.md`` and paste into
``docs/convergence.md``.  The same number of modes ``n`` is used on every link (``n`` bending
modes on each proximal link, ``n`` axial modes on each distal link, ``n_e = 4 n``).
"""

from __future__ import annotations

import numpy as np

from adeptsim import reference
from adeptsim.model import modal
from adeptsim.robot import Link, Robot


def main() -> None:
    ref = reference.load()["table_2_3"]
    X = np.array(ref["points"], dtype=float)
    amm = np.array(ref["amm"], dtype=float)
    base = Robot()
    modes = range(1, 7)
    f = {}
    for n in modes:
        r = Robot(proximal=Link(base.proximal.length, base.proximal.diameter, n),
                  distal=Link(base.distal.length, base.distal.diameter, n))
        f[n] = modal.frequencies(r, X, n=3)
    heads = " | ".join(f"[{x:g}, {y:g}]" for x, y in X)
    for i in range(3):
        print(f"\n**f{i + 1} [Hz]**\n")
        print(f"| modes per link | {heads} |")
        print("|---" * (len(X) + 1) + "|")
        for n in modes:
            print(f"| {n} | " + " | ".join(f"{v:.2f}" for v in f[n][:, i]) + " |")
        print("| Table 2.3 AMM | " + " | ".join(f"{v:g}" for v in amm[:, i]) + " |")
        dev = (f[3][:, i] / amm[:, i] - 1) * 100
        print("| 3 vs Table 2.3 [%] | " + " | ".join(f"{v:+.3f}" for v in dev) + " |")
        d6 = (f[3][:, i] / f[6][:, i] - 1) * 100
        print("| 3 vs 6 modes [%] | " + " | ".join(f"{v:+.3f}" for v in d6) + " |")


if __name__ == "__main__":
    main()
