"""Every run of the thesis's chapters 2-4 and of the report's own chapters ("Time-optimal on
the elastic robot", "Beyond the thesis: vibration suppression", "Closed-loop tracking", and,
with Exudyn, "The model against finite elements"), as (stage, base case, overrides, options), and their
execution.

``adeptsim reproduce`` executes this list in-process (each run through the same pipeline as
the CLI: artefact identity, atomic writes) into ``<out>/artefacts/`` and then builds the
report over that folder (:mod:`adeptsim.report` only reads the artefacts).  A run (or an
upstream stage) whose identity is already stored is not computed again, so a second ``make
thesis`` only redoes what changed, and runs that share a path and a law compute them once.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from ..pipeline import STAGES, case_folder
from ..store import run_stage
from ..spec import load_case
from .. import variants
from ..variants import law_overrides, path_overrides

#: The thesis's path and law variants as overrides (:mod:`adeptsim.variants`).
PATHS = {name: path_overrides(name) for name in variants.PATHS}
LAWS = {name: law_overrides(name) for name in variants.LAWS}
TABLE_POINTS = [[0.5, 0.1], [0.4, 0.2], [0.35, 0.3], [0.3, 0.4], [0.2, 0.5], [0.0, 0.6]]
TOOL_MASSES = (0.0, 1.0, 10.0, 100.0)
GRID = 120

# "Time-optimal on the elastic robot" (report/elastic_section.py): sets 1-3, Lamé path d = e = 25 mm.
# The motors that the thesis's trajectory needs: max_torque is the peak elastic torque of the
# thesis's own 7th-degree law on the set (`adeptsim simulate cases/thesis/setN.yaml --json`:
# set 1 35.76 / 28.81 N m, set 2 62.18 / 61.62, set 3 607.91 / 388.97), rounded up to 0.5 N m,
# the same on both motors; max_speed 30 rad/s (that law's joint rates, `adeptsim ik`: 11.98,
# 8.36 and 16.72 rad/s).
MOTORS = {
    "set1": {"max_torque": [36.0, 36.0], "max_speed": [30.0, 30.0]},
    "set2": {"max_torque": [62.5, 62.5], "max_speed": [30.0, 30.0]},
    "set3": {"max_torque": [608.0, 608.0], "max_speed": [30.0, 30.0]},
}
# The jerk the thesis's trajectory has: the 7th-degree law's peak path jerk, 52.5 L / t_f^3 with
# the path length L = 0.3843 m (747.3, 253.8 and 2030.2 m/s^3), rounded up to 10 m/s^3; the
# jerk-limited time_optimal law (run (c) below) gets it as its profile.max_jerk.
MAX_JERK = {"set1": 750.0, "set2": 260.0, "set3": 2040.0}
# The shaper of run (b): ZVD on modes 1-2 in task space.  Measured on time_optimal under these
# limits (cycle time / peak elastic torque against the limit / settling, undamped, 10 um):
# ZV is shorter (set 1 0.155 s, set 2 0.250 s) but 5 % and 9 % over the limit and on set 2
# settles only 0.198 s after t_f; MZV (0.159, 0.259 s) is 2 % and 5 % over and does not settle
# on set 2; EI is as long as ZVD (0.162, 0.267 s), further over the limit (2.5 %, 3 %) and
# settles 0.2 s after t_f on set 2;
# ZVD (0.163, 0.267 s) is within 0.6 % and 0.2 % of the limit and inside the band at t_f on
# both.  No shaper settles set 3 (its limit lets time_optimal run in 0.08 s).
SHAPER = "profile.shaper={type: zvd, modes: [1, 2], space: task}"
#: subfolder of the artefacts for those runs (the thesis's chapter-4 case folders stay as they are)
ELASTIC_FOLDER = "elastic"
# ``adeptsim reproduce --studies``: per set, a small `adeptsim optimize` study of the same problem
# (the set's motors and simulation settings, total_time subject to the limit and settling) that
# searches the blend with elastic_optimal; its first trial is elastic_optimal on the set's Lamé
# path (run (d)), so its best is never slower than that row.  Each trial is one optimal control
# problem (~10-20 s), hence the small budget.
STUDY_TRIALS = 8
STUDY_SPACE = ("{path.blend.type: [lame, clothoid], path.blend.d: {low: 0.015, high: 0.025}, "
               "path.blend.e: {low: 0.015, high: 0.175}, profile.law: [elastic_optimal]}")


@dataclass
class Run:
    stage: str
    case: str          # base case file, relative to the cases folder
    overrides: list[str]
    options: dict[str, Any] = field(default_factory=dict)
    label: str = ""
    folder: str = ""   # subfolder of the root for the case folder ("" = the root itself)


def _motors(limits: dict) -> str:
    t, w = limits["max_torque"], limits["max_speed"]
    return f"robot.motors={{max_torque: [{t[0]:g}, {t[1]:g}], max_speed: [{w[0]:g}, {w[1]:g}]}}"


def elastic_runs() -> list[Run]:
    """Sets 1-3 under the motors their thesis trajectory needs (MOTORS): (a) time_optimal
    (TOPP-RA on the rigid model), (b) the same with the ZVD shaper, (c) with the thesis law's
    peak jerk as ``profile.max_jerk``, (d) elastic_optimal.  (e), the thesis's 7th-degree law at
    the set's own t_f, is the chapter-4 run "setN lame poly7" of :func:`thesis_runs`."""
    runs = []
    for s in ("set1", "set2", "set3"):
        base = PATHS["lame"] + [_motors(MOTORS[s])]
        for label, sets in (("time_optimal", ["profile.law=time_optimal"]),
                            ("time_optimal + zvd", ["profile.law=time_optimal", SHAPER]),
                            ("time_optimal + max_jerk", ["profile.law=time_optimal", f"profile.max_jerk={MAX_JERK[s]:g}"]),
                            ("elastic_optimal", ["profile.law=elastic_optimal"])):
            runs.append(Run("simulate", f"{s}.yaml", base + sets, label=f"{s} elastic robot: {label}",
                            folder=ELASTIC_FOLDER))
    return runs


@dataclass
class Study:
    """One `adeptsim optimize` study (into ``root/folder``) whose best design is then simulated
    through the pipeline into ``root/best_folder`` as the case ``<set>-optimize-best``."""
    set: str
    case: str          # base case file, relative to the cases folder
    overrides: list[str]
    folder: str        # the study's out dir, relative to the root
    best_folder: str   # where the simulate artefact of best.yaml goes, relative to the root
    label: str = ""


def elastic_studies(sets: tuple[str, ...] = ("set1", "set2", "set3"), trials: int = STUDY_TRIALS,
                    ocp_intervals: int | None = None) -> list[Study]:
    """The studies of ``adeptsim reproduce --studies`` (the only place they are defined).
    ``ocp_intervals`` (default: the case's, as in run (d)) and ``trials`` let tests shrink them."""
    out = []
    for s in sets:
        lim = max(MOTORS[s]["max_torque"])
        sets_ = [f"name={s}-optimize"] + PATHS["lame"] + [_motors(MOTORS[s]), "profile.law=elastic_optimal"]
        if ocp_intervals is not None:
            sets_.append(f"profile.ocp_intervals={int(ocp_intervals)}")
        sets_.append(f"optimize={{space: {STUDY_SPACE}, objectives: [total_time], "
                     f"constraints: {{max_torque_nm: {lim:g}, settled: true}}, trials: {int(trials)}, seed: 0}}")
        out.append(Study(s, f"{s}.yaml", sets_, folder=f"{ELASTIC_FOLDER}/optimize-{s}", best_folder=ELASTIC_FOLDER,
                         label=f"{s} elastic robot: optimize's best ({trials} trials)"))
    return out


def execute_study(study: Study, cases_dir: Path, root: Path, log: Callable[[str], None] | None = None) -> Path:
    """Run (or resume: finished trials are kept in its ``study.db``) the study with one job and
    no figures, then simulate its ``best.yaml``; return that simulate artefact's path."""
    from ..errors import ArtifactError
    from ..study.optimize_run import run as optimize

    case = load_case(cases_dir / study.case, study.overrides)
    out_dir = Path(root) / study.folder
    optimize(case, out_dir, jobs=1, figures=False, log=log)
    best_file = out_dir / "best.yaml"
    if not best_file.exists():
        raise ArtifactError(f"{out_dir}: the study found no feasible design (no best.yaml)")
    best = load_case(best_file, [f"name={study.set}-optimize-best"])
    art = run_stage("simulate", best, root=root, folder=case_folder(best, Path(root) / study.best_folder, best),
                    log=log)
    return art.path


def thesis_runs(include_simulation: bool = True, shaping: bool = True, tracking: bool = True,
                elastic: bool = True) -> list[Run]:
    """The runs of chapters 2-4 (with ``include_simulation`` the chapter-4 simulations, the
    elastic-robot section (``elastic``), the rows of the shaping chapter (``shaping``) and the
    closed-loop runs (``tracking``))."""
    runs: list[Run] = []
    # chapter 2: Tables 2.3, 2.5, 2.6 and the frequency maps of figures 2.10-2.13
    runs.append(Run("modal", "ch2.yaml", [], dict(points=TABLE_POINTS, payload=0.0), label="Table 2.3"))
    runs.append(Run("modal", "ch2.yaml", [], dict(points=TABLE_POINTS, payload=0.0, load=(100.0, 0.0)),
                    label="Table 2.5"))
    runs.append(Run("modal", "ch2.yaml", [], dict(points=TABLE_POINTS, payload=0.0, load=(0.0, 100.0)),
                    label="Table 2.6"))
    for m in TOOL_MASSES:
        runs.append(Run("modal", "ch2.yaml", [], dict(grid=GRID, payload=m),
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
        if elastic:
            runs += elastic_runs()
        if shaping:
            runs += shaping_runs()
        if tracking:
            runs += tracking_runs()
    return runs


# "Beyond the thesis: vibration suppression" (report/shaping.py, docs/shaping.md): for sets 1-3
# (Lamé path), each law without and with each input shaper (modes 1 and 2, `frequency: auto`),
# one `shaping` artefact each (undamped residual, peak torque, ...; settling with 1 % damping);
# the residual histories of set 2's unshaped and ZVD rows; the sensitivity curves of set 2's
# bang-bang law (the `shape` stage with its defaults: ZV, ZVD, EI at r = 0.7 ... 1.3).
SHAPING_FOLDER = "shaping"
SHAPING_SETS = ("set1", "set2", "set3")
SHAPING_LAWS = ("poly7", "trapezoid_1_8", "bangbang")
#: (label, shaper type or None, space)
SHAPING_VARIANTS = (("none", None, None), ("zv", "zv", "task"), ("zvd", "zvd", "task"), ("mzv", "mzv", "task"),
                    ("ei", "ei", "task"), ("2hump_ei", "2hump_ei", "task"), ("zvd (path space)", "zvd", "path"))
#: rows whose residual history the chapter's figure shows: (set, labels)
SHAPING_HISTORIES = ("set2", ("none", "zvd"))


def shaping_overrides(law: str, shaper: str | None, space: str | None) -> list[str]:
    """``--set`` overrides of one row: the law of :data:`LAWS`, and the shaper on modes 1 and 2."""
    out = list(LAWS[law])
    if shaper is not None:
        out.append(f"profile.shaper={{type: {shaper}, modes: [1, 2], space: {space}}}")
    return out


def shaping_runs(sets=SHAPING_SETS, laws=SHAPING_LAWS, variants=SHAPING_VARIANTS, *, damped: bool = True,
                 sensitivity: bool = True) -> list[Run]:
    """The chapter's runs (``damped=False``: no settling run; ``sensitivity=False``: no curves);
    arguments other than the defaults let tests shrink it."""
    runs = []
    for s in sets:
        for law in laws:
            for label, shaper, space in variants:
                opts = {} if damped else {"damping_ratio": 0.0}
                if s == SHAPING_HISTORIES[0] and label in SHAPING_HISTORIES[1]:
                    opts["history"] = True
                runs.append(Run("shaping", f"{s}.yaml", shaping_overrides(law, shaper, space), opts,
                                label=f"shaping {s} {law} {label}", folder=SHAPING_FOLDER))
    if sensitivity:
        runs.append(Run("shape", "set2.yaml", list(LAWS["bangbang"]), label="shaping sensitivity set2 bangbang",
                        folder=SHAPING_FOLDER))
    return runs


# "Closed-loop tracking" (report/tracking_section.py, docs/control.md): sets 1-3 with the thesis's
# 7th-degree law on the Lamé path (d = e = 25 mm), the perfect controller of chapter 4 replaced by
# a sampled PD per motor (`adeptsim track`) at three bandwidths, with the rigid and the elastic
# feedforward, without and with the shaper of the elastic section (SHAPER: ZVD on modes 1-2 in
# task space; in the shaping chapter the smallest residual of the 7th-degree law on sets 1 and 3,
# 0.004 and 4.9 um, on set 2 0.13 um against MZV's 0.065).  The sets as the thesis has them
# (undamped, 20 kHz), so the unshaped runs' simulate is chapter 4's own (simulate does not read
# `control`); the servo at the sampling rate, no delay, exact angles, no torque limit.
# The thesis model has no motor rotor: docs/control.md measures, on set 2 at 30 Hz and 5 kHz, an
# unstable sampled loop with 0 and 0.01 kg m^2 rotors, a barely stable one with 0.1 (1.3 dB,
# 0.03 degrees) and 28 dB, 60 degrees with 1 kg m^2: TRACKING_ROTOR is 1 kg m^2.  Measured here
# (20 kHz, undamped): with 1 kg m^2 all 36 runs are stable, max |z| at the pick pose 1 + 4e-8 to
# 1 + 5.4e-7 (the undamped modes on the unit circle); with 0.01 kg m^2 the 100 Hz loop diverges
# on sets 2 and 3.  10 Hz is the soft loop of docs/control.md, 100 Hz the stiff one.  Cost: the 36
# track runs and the 3 shaped simulate runs take 29 s (2 loaded cores) and ~400 MB (each case
# folder shows its upstream artefacts as stamped copies).
TRACKING_FOLDER = "tracking"
TRACKING_SETS = ("set1", "set2", "set3")
TRACKING_BANDWIDTHS = (10.0, 30.0, 100.0)
TRACKING_FEEDFORWARD = ("rigid", "elastic")
#: (label, the shaper's override or None)
TRACKING_SHAPERS = (("none", None), ("zvd", SHAPER))
TRACKING_ROTOR = 1.0     # kg m^2 per motor
TRACKING_DAMPING = 0.7   # the PD's damping ratio (the schema's default)


def tracking_control(bandwidth_hz: float, feedforward: str, rotor_inertia: float = TRACKING_ROTOR) -> str:
    """The ``control`` override of one tracking run: a PD of ``bandwidth_hz`` per motor at the
    sampling rate (``servo_rate_hz`` left to its default, ``sampling.rate``)."""
    return (f"control={{type: pd, bandwidth_hz: {float(bandwidth_hz):g}, damping_ratio: {TRACKING_DAMPING:g}, "
            f"feedforward: {feedforward}, rotor_inertia: [{float(rotor_inertia):g}, {float(rotor_inertia):g}]}}")


def tracking_runs(sets=TRACKING_SETS, bandwidths=TRACKING_BANDWIDTHS, feedforward=TRACKING_FEEDFORWARD,
                  shapers=TRACKING_SHAPERS, rotor_inertia: float = TRACKING_ROTOR) -> list[Run]:
    """The section's ``track`` runs, per set: shaper x bandwidth x feedforward (arguments other
    than the defaults let tests shrink it)."""
    runs = []
    for s in sets:
        for label, shaper in shapers:
            for bw in bandwidths:
                for ff in feedforward:
                    sets_ = PATHS["lame"] + LAWS["poly7"] + ([shaper] if shaper else []) + \
                        [tracking_control(bw, ff, rotor_inertia)]
                    runs.append(Run("track", f"{s}.yaml", sets_, label=f"tracking {s} pd {float(bw):g} Hz {ff} {label}",
                                    folder=TRACKING_FOLDER))
    return runs


# "The model against finite elements" (report/fe_check.py; `adeptsim reproduce` when Exudyn is
# installed, or with `--fecheck`):
# sets 1 and 2 with the 7th-degree law and the 1/8 trapezoid; the AMM without (the thesis's
# model) and with two distal bending modes, linearised and nonlinear, each against the FE
# replay (4 elements per link) of its actuated angles (the same q_a(t) for all three: the
# rigid inverse kinematics of the desired trajectory).
FECHECK_FOLDER = "fecheck"
FECHECK_RUNS = {"set1-poly7": ("set1", LAWS["poly7"]), "set1-trap8": ("set1", LAWS["trapezoid_1_8"]),
                "set2-poly7": ("set2", LAWS["poly7"]), "set2-trap8": ("set2", LAWS["trapezoid_1_8"])}
#: AMM variant -> (distal bending modes, nonlinear)
FECHECK_MODELS = {"bending_0": (0, False), "bending_2": (2, False), "bending_2_nonlinear": (2, True)}
FECHECK_ELEMENTS = 4


def fecheck_runs(runs=tuple(FECHECK_RUNS), models=tuple(FECHECK_MODELS),
                 n_elements: int = FECHECK_ELEMENTS) -> list[Run]:
    """The section's runs (``runs``, ``models``: keys of :data:`FECHECK_RUNS`, :data:`FECHECK_MODELS`)."""
    out = []
    for run in runs:
        s, law = FECHECK_RUNS[run]
        for key in models:
            nb, nl = FECHECK_MODELS[key]
            opts = {"replay": True, "n_elements": int(n_elements), **({"nonlinear": True} if nl else {})}
            out.append(Run("fecheck", f"{s}.yaml", list(law) + [f"robot.distal.n_bending_modes={nb}"], opts,
                           label=f"fecheck {run} {key}", folder=FECHECK_FOLDER))
    return out


def execute(run: Run, cases_dir: Path, root: Path, log: Callable[[str], None] | None = None) -> Path:
    """Run one entry into ``root`` (nothing is computed when its identity is stored); return the
    artefact's path in its case folder."""
    case = load_case(cases_dir / run.case, run.overrides)
    base = load_case(cases_dir / run.case) if run.overrides else case
    parent = Path(root) / run.folder if run.folder else Path(root)
    art = run_stage(run.stage, case, root=root, folder=case_folder(case, parent, base), options=dict(run.options),
                    log=log)
    return art.path


def execute_all(runs: list[Run], cases_dir: Path, root: Path, progress: Callable[..., None] | None = None,
                log: Callable[[str], None] | None = None) -> list[Path]:
    """:func:`execute` every run in order; ``progress(fraction, note=...)`` before and after each."""
    n, paths = len(runs), []
    for i, run in enumerate(runs):
        if progress:
            progress(i / n, note=f"run {i + 1}/{n}: {run.stage} {run.label}")
        paths.append(execute(run, cases_dir, root, log=log))
        if progress:
            progress((i + 1) / n, note=f"{i + 1}/{n} runs done")
    return paths
