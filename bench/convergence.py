"""Convergence of the Table 2.3 frequencies with the number of assumed modes per link.

Run: ``.venv/bin/python bench/convergence.py > /tmp/conv.md`` and paste into
``docs/convergence.md``.  The same number of modes ``n`` is used on every link (``n`` bending
modes on each proximal link, ``n`` axial modes on each distal link, ``n_e = 4 n``).

``--distal``: instead, the first four frequencies with ``robot.distal.n_bending_modes`` = 0..6
(3 proximal bending and 3 distal axial modes) and with 8 / 8 / 4 modes (the AMM converged),
next to the FE model of ``adeptsim fecheck`` with 8 and 16 ANCF elements per link, and with 16
and its proximal links made axially rigid as the AMM's (``proximal_axial_factor`` 100), when
Exudyn is installed.
"""

from __future__ import annotations

import numpy as np

from adeptsim import reference
from adeptsim.model import modal
from adeptsim.robot import Link, Robot

import sys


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


def distal() -> None:
    ref = reference.load()["table_2_3"]
    X = np.array(ref["points"], dtype=float)
    base = Robot()
    f = {}
    for nb in range(0, 7):
        r = Robot(distal=Link(base.distal.length, base.distal.diameter, 3, nb))
        f[nb] = modal.frequencies(r, X, n=4)
    conv = Robot(proximal=Link(base.proximal.length, base.proximal.diameter, 8),
                 distal=Link(base.distal.length, base.distal.diameter, 8, 4))
    f["8 / 8 / 4"] = modal.frequencies(conv, X, n=4)
    fe = {}
    try:
        from adeptsim.fe.model import build_fe
        from adeptsim.fe.modal import fe_modes

        for ne in (8, 16):
            fe[ne] = np.array([fe_modes(build_fe(base, x, n_elements=ne), base, 4)["frequencies_hz"] for x in X])
        fe["16 elements/link, proximal links axially rigid"] = np.array([fe_modes(build_fe(
            base, x, n_elements=16, proximal_axial_factor=100.0), base, 4)["frequencies_hz"] for x in X])
    except ImportError:
        pass
    heads = " | ".join(f"[{x:g}, {y:g}]" for x, y in X)
    for i in range(4):
        print(f"\n**f{i + 1} [Hz]**\n")
        print(f"| distal bending modes | {heads} |")
        print("|---" * (len(X) + 1) + "|")
        for nb in f:
            print(f"| {nb} | " + " | ".join(f"{v:.2f}" for v in f[nb][:, i]) + " |")
        for ne in fe:
            label = f"FE, {ne} elements/link" if isinstance(ne, int) else f"FE, {ne}"
            print(f"| {label} | " + " | ".join(f"{v:.2f}" for v in fe[ne][:, i]) + " |")
        if 16 in fe:
            for nb in (0, 2, 3, "8 / 8 / 4"):
                d = (f[nb][:, i] / fe[16][:, i] - 1) * 100
                print(f"| {nb} modes vs FE 16 [%] | " + " | ".join(f"{v:+.2f}" for v in d) + " |")
            rig = fe["16 elements/link, proximal links axially rigid"]
            for nb in (2, "8 / 8 / 4"):
                d = (f[nb][:, i] / rig[:, i] - 1) * 100
                print(f"| {nb} modes vs FE 16 axially rigid proximal [%] | " + " | ".join(f"{v:+.2f}" for v in d) + " |")


if __name__ == "__main__":
    distal() if "--distal" in sys.argv[1:] else main()
