"""Every run of the thesis's chapters 2-4, as (stage, base case, overrides, options).

``adeptsim reproduce`` executes this list in-process (each run through the same pipeline as
the CLI: artefact identity, atomic writes) into ``<out>/artefacts/`` and then builds the
report over that folder.  A run (or an upstream stage) whose identity is already stored is
not computed again, so a second ``make thesis`` only redoes what changed, and runs that share
a path and a law compute them once.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from ..pipeline import STAGES, case_folder, run_stage
from ..spec import load_case

PATHS = {
    "lame": ["path.blend.type=lame", "path.blend.d=0.025", "path.blend.e=0.025"],
    "clothoid": ["path.blend.type=clothoid", "path.blend.d=0.025", "path.blend.e=0.025"],
    "polar": ["path.blend.type=polar", "path.blend.d=0.025", "path.blend.e=0.025"],
    "lame_ext": ["path.blend.type=lame", "path.blend.d=0.025", "path.blend.e=0.175"],
    "lame_ext_3_1": ["path.blend.type=lame", "path.blend.d=0.025", "path.blend.e=0.0445"],
    "clothoid_ext": ["path.blend.type=clothoid", "path.blend.d=0.025", "path.blend.e=0.044"],
}
LAWS = {
    "poly7": ["profile.law=poly7"],
    "bangbang": ["profile.law=bangbang"],
    "trapezoid_1_4": ["profile.law=trapezoid", "profile.accel_fraction=0.25"],
    "trapezoid_1_8": ["profile.law=trapezoid", "profile.accel_fraction=0.125"],
}
TABLE_POINTS = [[0.5, 0.1], [0.4, 0.2], [0.35, 0.3], [0.3, 0.4], [0.2, 0.5], [0.0, 0.6]]
TOOL_MASSES = (0.0, 1.0, 10.0, 100.0)
GRID = 120


@dataclass
class Run:
    stage: str
    case: str          # base case file, relative to the cases folder
    overrides: list[str]
    options: dict[str, Any] = field(default_factory=dict)
    label: str = ""


def thesis_runs(include_simulation: bool = True) -> list[Run]:
    runs: list[Run] = []
    # chapter 2: Tables 2.3, 2.5, 2.6 and the frequency maps of figures 2.10-2.13
    runs.append(Run("modal", "ch2.yaml", [], dict(points=TABLE_POINTS, tool_mass=0.0), label="Table 2.3"))
    runs.append(Run("modal", "ch2.yaml", [], dict(points=TABLE_POINTS, tool_mass=0.0, load=(100.0, 0.0)),
                    label="Table 2.5"))
    runs.append(Run("modal", "ch2.yaml", [], dict(points=TABLE_POINTS, tool_mass=0.0, load=(0.0, 100.0)),
                    label="Table 2.6"))
    for m in TOOL_MASSES:
        runs.append(Run("modal", "ch2.yaml", [], dict(grid=GRID, tool_mass=m),
                        label=f"frequency map {m:g} kg"))
    # chapter 3: 3 paths x 4 laws at t_f = 1 s; extended blends; cycle times; blend lengths
    for p in ("lame", "clothoid", "polar"):
        for law, sets in LAWS.items():
            runs.append(Run("ik", "chapter3.yaml", PATHS[p] + sets, label=f"ch3 {p} {law}"))
    for p in ("lame_ext_3_1", "clothoid_ext"):
        runs.append(Run("path", "chapter3.yaml", PATHS[p], label=f"ch3 {p}"))
    for tf in (0.5, 0.25):
        runs.append(Run("ik", "chapter3.yaml", PATHS["lame"] + LAWS["poly7"] + [f"profile.cycle_time={tf}"],
                        label=f"ch3 t_f = {tf} s"))
    for d in (0.0125, 0.00625):
        runs.append(Run("ik", "chapter3.yaml", ["path.blend.type=lame", f"path.blend.d={d}", f"path.blend.e={d}"]
                        + LAWS["poly7"], label=f"ch3 d = e = {d * 1e3:g} mm"))
    # chapter 4: frequencies along the cycle (figures 4.2, 4.9) and the simulation sets
    for s in ("set1", "set2"):
        for p in ("lame", "clothoid", "polar"):
            runs.append(Run("modal", f"{s}.yaml", PATHS[p], dict(along=True),
                            label=f"{s} {p} frequencies along"))
    if include_simulation and "simulate" in STAGES:
        for s in ("set1", "set2", "set3"):
            for p in ("lame", "clothoid", "polar"):
                for law, sets in LAWS.items():
                    runs.append(Run("simulate", f"{s}.yaml", PATHS[p] + sets, label=f"{s} {p} {law}"))
        for p in ("lame_ext", "clothoid_ext"):  # set 4's Lamé and clothoid columns are set 2's runs
            for law, sets in LAWS.items():
                runs.append(Run("simulate", "set4.yaml", PATHS[p] + sets, label=f"set4 {p} {law}"))
    return runs


def execute(run: Run, cases_dir: Path, root: Path, log: Callable[[str], None] | None = None) -> Path:
    """Run one entry into ``root`` (nothing is computed when its identity is stored); return the
    artefact's path in its case folder."""
    case = load_case(cases_dir / run.case, run.overrides)
    base = load_case(cases_dir / run.case) if run.overrides else case
    art = run_stage(run.stage, case, root=root, folder=case_folder(case, root, base), options=dict(run.options),
                    log=log)
    return art.path
