"""The thesis's tables rebuilt from artefacts: the project's value, the thesis's value and the
deviation in every cell, and a verdict per table.

Thesis values come from :mod:`adeptsim.reference` (one reference file) and are used only
here, to compare.  Every builder takes the artefact :class:`~.index.Index` and returns a
:class:`Table`; a table whose artefacts are missing says so in its verdict.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..reference import load as reference
from .index import PATH_NAMES, PROFILE_NAMES, PROFILES, Index

MM = 1e3
UM = 1e6


@dataclass
class Cell:
    ours: float | None
    thesis: float | None
    abs_tol: float = 0.0  # cells within this absolute difference are compared in absolute terms

    @property
    def deviation(self) -> float | None:
        """Relative deviation (ours - thesis) / |thesis| [%]."""
        if self.ours is None or self.thesis is None or not np.isfinite(self.ours) or self.thesis == 0:
            return None
        return 100.0 * (self.ours - self.thesis) / abs(self.thesis)


@dataclass
class Block:
    """One quantity of a table: rows x columns of cells."""

    quantity: str
    unit: str
    rows: list[str]
    cols: list[str]
    cells: list[list[Cell]]


@dataclass
class Table:
    id: str
    title: str
    blocks: list[Block]
    reproduced: bool | None  # True: within tolerance; False: differs; None: qualitative
    verdict: str
    tolerance: str = ""
    notes: list[str] = field(default_factory=list)
    figures: list[str] = field(default_factory=list)
    partial: bool = False  # reproduced within its tolerance on a stated part of the table only
    #: cells compared against a tolerance that have no artefact (``ours`` missing) while every
    #: computed one is within it: the table is "incomplete", not "differs"
    missing: int = 0

    @property
    def status(self) -> str:
        if self.missing and self.reproduced is not None:
            return "incomplete"
        if self.reproduced and self.partial:
            return "partly reproduced"
        return {True: "reproduced", False: "differs", None: "qualitative"}[self.reproduced]


def _completeness(t: Table, checked: list[Cell], ok_present: bool) -> Table:
    """Mark ``t`` incomplete when the cells ``checked`` against its tolerance are all within it
    where computed but some were not computed; the verdict says how many."""
    missing = sum(c.ours is None for c in checked)
    if missing and ok_present:
        t.missing = missing
        t.verdict = (f"{len(checked) - missing} of {len(checked)} compared cells computed, all within the "
                     f"tolerance; the other cells need their cases run (`adeptsim reproduce` runs them all)")
    return t


def _missing(tid: str, title: str, what: str) -> Table:
    return Table(tid, title, [], False, f"not computed: no {what} artefact in the report's input")


def _within(cells, rel_pct: float, abs_tol: float = 0.0, present_only: bool = False) -> bool:
    """Every cell within ``rel_pct`` % of the thesis (or ``abs_tol`` absolute); a missing cell
    fails, unless ``present_only`` (then only the computed cells are judged)."""
    if present_only:
        cells = [c for c in cells if c.ours is not None]
    ok = True
    for c in cells:
        if c.ours is None or not np.isfinite(c.ours):
            return False
        if abs(c.ours - c.thesis) <= abs_tol:
            continue
        ok &= c.deviation is not None and abs(c.deviation) <= rel_pct
    return ok


def _flat(block: Block, cols: list[str] | None = None):
    return [c for row in block.cells for j, c in enumerate(row) if cols is None or block.cols[j] in cols]


# ----------------------------------------------------------------------------- chapter 2
def _modal_entry(idx: Index, points, load=None):
    for e in reversed(idx.by_stage("modal")):
        j = e.art.json
        if j.get("points") == points and j.get("tool_mass_kg") == 0.0 and j.get("load_n") == load:
            return e
    return None


def table_2_3(idx: Index) -> Table:
    ref = reference()["table_2_3"]
    title = "Natural frequencies at six configurations, no tool mass (AMM)"
    e = _modal_entry(idx, ref["points"])
    if e is None:
        return _missing("2.3", title, "modal (Table 2.3 points, tool mass 0)")
    f = e.art.json["frequencies_hz"]
    rows = [f"[{x:g}, {y:g}]" for x, y in ref["points"]]
    cols = ["f1", "f2", "f3"]
    cells = [[Cell(f[i][k], ref["amm"][i][k]) for k in range(3)] for i in range(len(rows))]
    block = Block("frequency", "Hz", rows, cols, cells)
    ok = _within(_flat(block), 0.1)
    notes = ["The thesis compares the AMM's third frequency with the FEA's 5th or 6th mode. An "
             "independent beam FE model (docs/thesis_account.md) shows that FE modes at 1.4-2.1 kHz are mostly bending "
             "modes and axial modes only appear at 4.2-5.1 kHz, so that comparison is between different "
             "physical modes; the FEA column is not a target here."]
    return Table("2.3", title, [block], ok,
                 f"all 18 AMM frequencies within 0.1 %: {'yes' if ok else 'no'}", "0.1 %", notes,
                 ["fig_2_10", "fig_2_11", "fig_2_12", "fig_2_13"])


def _deflection_table(idx: Index, tid: str, key: str, load) -> Table:
    ref = reference()[key]
    title = f"Static end-effector deflection under F = ({load[0]:g}, {load[1]:g}) N (AMM)"
    e = _modal_entry(idx, ref["points"], load)
    if e is None:
        return _missing(tid, title, f"modal (Table {tid} points, --load {load[0]:g},{load[1]:g})")
    d = np.asarray(e.art.json["deflection_m"]) * UM
    rows = [f"[{x:g}, {y:g}]" for x, y in ref["points"]]
    cells = [[Cell(float(d[i][k]), ref["amm"][i][k], 0.01) for k in range(2)] for i in range(len(rows))]
    block = Block("deflection", "um", rows, ["dx", "dy"], cells)
    ok = _within(_flat(block), 0.2, abs_tol=0.01)
    return Table(tid, title, [block], ok,
                 f"all 12 deflections within 0.2 % (or 0.01 um near zero): {'yes' if ok else 'no'}",
                 "0.2 % or 0.01 um")


def table_2_5(idx: Index) -> Table:
    return _deflection_table(idx, "2.5", "table_2_5", [100.0, 0.0])


def table_2_6(idx: Index) -> Table:
    return _deflection_table(idx, "2.6", "table_2_6", [0.0, 100.0])


# ----------------------------------------------------------------------------- chapter 3
def table_3_1(idx: Index) -> Table:
    ref = reference()["table_3_1"]
    title = "Blend length of one corner"

    def length(path: str):
        e = idx.one("path", path=path)
        return None if e is None else e.art.json["blend_length_m"] * MM

    rows = [("Lamé (d = e = 25 mm)", length("lame"), ref["lame"]),
            ("clothoid (d = e = 25 mm)", length("clothoid"), ref["clothoid"]),
            ("polar (d = e = 25 mm)", length("polar"), ref["polar"]),
            ("extended Lamé (d = 25, e = 44.5 mm)", length("lame_ext_3_1"), ref["extended_lame"]),
            ("extended clothoid (d = 25, e = 44 mm; thesis e = 44.5 mm)", length("clothoid_ext"),
             ref["extended_clothoid"])]
    if all(r[1] is None for r in rows):
        return _missing("3.1", title, "path")
    block = Block("blend length", "mm", [r[0] for r in rows], ["length"],
                  [[Cell(r[1], r[2])] for r in rows])
    exact = [block.cells[i][0] for i in (0, 2, 3)]
    ok = all(c.ours is not None and abs(c.ours - c.thesis) <= 0.01 for c in exact)
    ok_present = all(abs(c.ours - c.thesis) <= 0.01 for c in exact if c.ours is not None)
    clo = block.cells[1][0]
    notes = [
        f"Symmetric clothoid: exact Fresnel integrals (scipy.special.fresnel, eq. 3.2 normalisation) "
        f"give {clo.ours:.3f} mm, not 41.333 mm; 41.998 mm is what the total path lengths of "
        "Tables 4.3 and 4.12 imply, so the printed 41.333 mm is inconsistent with the rest of the "
        "thesis (docs/thesis_account.md)." if clo.ours is not None else "clothoid not computed",
        "Extended clothoid: e = 44.5 mm lies beyond the ray-length ratio limit of the unsymmetric pair "
        "(eqs. 3.12-3.13; `adeptsim path` refuses it and names the largest admissible e), so the "
        "project evaluates e = 44 mm, the value section 4.4 uses.",
    ]
    return _completeness(Table("3.1", title, [block], ok,
                               "Lamé, polar and extended Lamé within 0.01 mm: " + ("yes" if ok else "no")
                               + "; clothoid rows differ for the reasons below", "0.01 mm", notes,
                               ["fig_3_5", "fig_3_6"]), exact, ok_present)


def _matrix(idx: Index, stage: str, study: str, paths: list[str], getter) -> list[list[float | None]]:
    out = []
    for law in PROFILES:
        row = []
        for p in paths:
            e = idx.one(stage, study=study, path=p, law=law)
            row.append(None if e is None else getter(e))
        out.append(row)
    return out


def _block(quantity, unit, paths, ours, thesis) -> Block:
    return Block(quantity, unit, [PROFILE_NAMES[p] for p in PROFILES], [PATH_NAMES[p] for p in paths],
                 [[Cell(ours[i][j], thesis[i][j]) for j in range(len(paths))] for i in range(len(PROFILES))])


def table_3_4(idx: Index) -> Table:
    ref = reference()["table_3_4"]
    paths = ["lame", "clothoid", "polar"]
    title = "Peak task-space speed and acceleration, t_f = 1 s"
    speed = _matrix(idx, "profile", "ch3", paths, lambda e: e.art.json["max_speed_m_s"])
    acc = _matrix(idx, "profile", "ch3", paths, lambda e: e.art.json["max_accel_m_s2"])
    if all(v is None for r in speed for v in r):
        return _missing("3.4", title, "chapter 3 profile")
    bs = _block("speed", "m/s", paths, speed, ref["speed"])
    ba = _block("acceleration", "m/s^2", paths, acc, ref["accel"])
    lp = ["Lamé", "polar"]
    polar18 = ba.cells[3][2]
    strict = [c for c in _flat(bs, lp) + _flat(ba, lp) if c is not polar18]
    ok = _within(strict, 0.5) and _within([polar18], 1.5)
    ok_present = _within(strict, 0.5, present_only=True) and _within([polar18], 1.5, present_only=True)
    clo = [abs(c.deviation) for c in _flat(bs, ["clothoid"]) + _flat(ba, ["clothoid"]) if c.deviation is not None]
    notes = ["Speed = s' L_total, acceleration = |T s'' L_total + kappa N (s' L_total)^2|, both found "
             "analytically (refined between samples), not on the sample grid.",
             f"Clothoid column: deviations up to {max(clo):.1f} % because the thesis's clothoid length "
             "(Table 3.1, 41.333 mm) is not what exact Fresnel integrals give (41.998 mm)."
             if clo else "clothoid column not computed"]
    return _completeness(Table("3.4", title, [bs, ba], ok,
                               "Lamé and polar within 0.5 % (polar 1/8 trapezoid within 1.5 %): "
                               + ("yes" if ok else "no"), "0.5 % (1.5 % polar 1/8)", notes,
                               ["fig_3_7", "fig_3_8", "fig_3_9", "fig_3_10"]), strict + [polar18], ok_present)


def table_3_5(idx: Index) -> Table:
    ref = reference()["table_3_5"]
    paths = ["lame", "clothoid", "polar"]
    title = "Peak actuated joint rate and acceleration, t_f = 1 s (rigid IK)"
    rate = _matrix(idx, "ik", "ch3", paths, lambda e: max(e.art.json["max_joint_rate_rad_s"]))
    acc = _matrix(idx, "ik", "ch3", paths, lambda e: max(e.art.json["max_joint_accel_rad_s2"]))
    if all(v is None for r in rate for v in r):
        return _missing("3.5", title, "chapter 3 ik")
    notes = ["docs/thesis_account.md: no reachable placement of the cycle with the Table 2.2 geometry gives a peak "
             "joint rate below 1.38 rad/s, while the table lists 0.84 rad/s (a 0.84 m/s end effector on a "
             "0.24 m proximal link already needs about 3.5 rad/s). The table cannot be reproduced and was "
             "not tuned to. The profile ranking of the accelerations (1/8 > poly7 > 1/4 > bang-bang) and "
             "the path ranking of the rates (Lamé > clothoid > polar) agree with the thesis."]
    return Table("3.5", title, [_block("joint rate", "rad/s", paths, rate, ref["rate"]),
                                _block("joint acceleration", "rad/s^2", paths, acc, ref["accel"])],
                 False, "not reproducible with the thesis geometry (see note)", "", notes,
                 ["fig_3_11", "fig_3_12", "fig_3_13", "fig_3_14", "fig_3_15", "fig_3_16"])


CH2_CH3 = [table_2_3, table_2_5, table_2_6, table_3_1, table_3_4, table_3_5]


# ----------------------------------------------------------------------------- chapter 4
SET_PATHS = {"set1": ["lame", "clothoid", "polar"], "set2": ["lame", "clothoid", "polar"],
             "set3": ["lame", "clothoid", "polar"], "set4": ["lame", "clothoid", "lame_ext", "clothoid_ext"]}
SET_TITLES = {"set1": "set 1 (0.1 kg, t_f = 0.3 s)", "set2": "set 2 (6 kg, t_f = 0.43 s)",
              "set3": "set 3 (6 kg, t_f = 0.215 s)", "set4": "set 4 (6 kg, t_f = 0.43 s, extended blends)"}


def _sim(idx: Index, study: str, key, scale: float = 1.0):
    paths = SET_PATHS[study]

    def get(e):
        v = e.art.json.get(key) if isinstance(key, str) else key(e.art.json)
        return None if v is None else float(v) * scale

    return _matrix(idx, "simulate", study, paths, get)


def _have(m) -> bool:
    return any(v is not None for r in m for v in r)


def _spearman(x, y) -> float:
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    rx, ry = np.argsort(np.argsort(x[ok])), np.argsort(np.argsort(y[ok]))
    return float(np.corrcoef(rx, ry)[0, 1]) if ok.sum() > 2 else float("nan")


def _big_deviations(block: Block, limit: float) -> list[str]:
    out = []
    for r, row in zip(block.rows, block.cells):
        for col, c in zip(block.cols, row):
            if c.deviation is not None and abs(c.deviation) > limit:
                out.append(f"{r} / {col}: {c.deviation:+.0f} %")
    return out


TORQUE_CAUSES = (
    "Likely causes of torque deviations (inputs held at docs/thesis_account.md's values, not tuned): the "
    "placement of the cycle (figure 4.1 is missing; docs/thesis_account.md's placement reproduces the frequency "
    "bands of 4.1.1/4.2.1), the gravity direction and the payload's inertia model (a point mass "
    "here), and the thesis's 10 MHz fixed-step integration of a model whose printed matrices contain "
    "errata. The peak torque includes the vibration torques, so it is sensitive to the excitation "
    "at the law's discontinuities.")


def table_terminal(idx: Index, tid: str, study: str) -> Table:
    ref = reference()[f"table_4_{tid.split('.')[1]}"]
    title = f"Terminal end-effector state at t_f, averaged over the paths, {SET_TITLES[study]}"
    cols = ["x_rel [mm]", "y_rel [mm]", "xdot [m/s]", "ydot [m/s]", "xddot [m/s^2]", "yddot [m/s^2]"]
    rows, cells, found = [], [], False
    for i, law in enumerate(PROFILES):
        es = [idx.one("simulate", study=study, path=p, law=law) for p in SET_PATHS[study]]
        es = [e for e in es if e is not None]
        found |= bool(es)
        vals = [None] * 6
        if es:
            j = [e.art.json for e in es]
            pos = np.mean([x["terminal_position_error_m"] for x in j], axis=0) * MM
            vel = np.mean([x["terminal_velocity_error_m_s"] for x in j], axis=0)
            acc = np.mean([x["terminal_accel_error_m_s2"] for x in j], axis=0)
            vals = [*pos, *vel, *acc]
        rows.append(PROFILE_NAMES[law])
        cells.append([Cell(None if v is None else float(v), ref["rows"][i][k]) for k, v in enumerate(vals)])
    if not found:
        return _missing(tid, title, f"{study} simulate")
    block = Block("terminal state (actual - desired)", "see columns", rows, cols, cells)
    pos = [c for row in cells for c in row[:2] if c.ours is not None]
    order = [abs(c.ours) < 10 * max(abs(c.thesis), 1e-3) and abs(c.thesis) < 10 * max(abs(c.ours), 1e-3)
             for c in pos]
    notes = ["The terminal state samples the residual vibration at one instant, so its sign and size depend "
             "on the phase of the vibration at t_f (a fraction of a period of f1 changes it completely); "
             "only the order of magnitude is comparable.",
             f"Position errors within a factor 10 of the thesis's (or both below 1 um): {sum(order)} of {len(order)}."]
    return Table(tid, title, [block], None, "qualitative: micrometre-level terminal position errors in both, "
                 "phase-sensitive details differ", "", notes)


#: Laws whose peak speed is not raised by vibration (no jump before the speed peak, or the peak
#: at the jump itself): their peak speeds are compared within this tolerance (Tables 4.3, 4.7).
SMOOTH_SPEED_LAWS = ("poly7", "bangbang")
SMOOTH_SPEED_TOL_PCT = 1.0


def table_peaks(idx: Index, tid: str, study: str) -> Table:
    ref = reference()[f"table_4_{tid.split('.')[1]}"]
    paths = SET_PATHS[study]
    title = f"Peak speed and acceleration of the simulated (elastic) motion, {SET_TITLES[study]}"
    speed = _sim(idx, study, "max_speed_m_s")
    acc = _sim(idx, study, "max_accel_m_s2")
    acc_des = _sim(idx, study, "max_accel_desired_m_s2")
    if not _have(speed):
        return _missing(tid, title, f"{study} simulate")
    bs = _block("peak speed", "m/s", paths, speed, ref["speed"])
    ba = _block("peak acceleration", "m/s^2", paths, acc, ref["accel"])
    speed_des = _sim(idx, study, "max_speed_desired_m_s")
    smooth = [i for i, p in enumerate(PROFILES) if p in SMOOTH_SPEED_LAWS]
    smooth_cells = [c for i in smooth for c in bs.cells[i]]
    ok_speed = _within(smooth_cells, SMOOTH_SPEED_TOL_PCT)
    ok_speed_present = _within(smooth_cells, SMOOTH_SPEED_TOL_PCT, present_only=True)
    excess = [100 * (a / d - 1) for ra, rd in zip(acc, acc_des) for a, d in zip(ra, rd) if a and d]

    def over(values, i):
        return [100 * (v / d - 1) for v, d in zip(values[i], speed_des[i]) if v and d]

    trap = [i for i in range(len(PROFILES)) if i not in smooth]
    ours_over = [x for i in trap for x in over(speed, i)]
    thesis_over = [x for i in trap for x in over(ref["speed"], i)]
    in_half = sum(abs(c.deviation) <= 0.5 for i in smooth for c in bs.cells[i] if c.deviation is not None)
    notes = [f"Peak speeds of the 7th-degree polynomial and bang-bang laws: {in_half} of {2 * len(paths)} cells "
             f"within 0.5 % of the thesis, all within {SMOOTH_SPEED_TOL_PCT:g} %: "
             f"{'yes' if ok_speed else 'no'}.",
             "Trapezoid peak speeds: the vibration set off by the acceleration jumps at t_f/8 or t_f/4 adds its "
             "velocity to the desired one. Over the desired peak speed (ours, which reproduces Table 3.4), ours "
             f"are {min(ours_over):.1f} to {max(ours_over):.1f} % higher, the thesis's {min(thesis_over):.1f} to "
             f"{max(thesis_over):.1f} %: the thesis's vibration after a jump is smaller than ours. Ours follows "
             "the closed form of a suddenly applied load (tests/test_dynamics.py, step response), so these cells "
             "are not forced to agree." if ours_over and thesis_over else
             "Trapezoid peak speeds: not available.",
             f"Our actual peak accelerations exceed the desired trajectory's by {min(excess):.0f} to "
             f"{max(excess):.0f} % (vibration adds to them); the thesis's exceed theirs by 2-16 %.",
             "Acceleration cells deviating from the thesis by more than 5 %: "
             + ("; ".join(_big_deviations(ba, 5.0)) or "none") + ". The acceleration peak is the sum of "
             "the desired peak and the vibration at that instant, and a jump of the desired jerk J or acceleration "
             "dA sets off a vibration of acceleration amplitude about J / omega_1 or dA (at the Lamé and polar "
             "junctions with the traverse the curvature derivative jumps). The thesis's vibration amplitudes are "
             "smaller than this closed form by a factor of 2 or more (its 10 MHz Simulink model is not available; "
             "docs/thesis_account.md)."]
    effect = bool(excess) and min(excess) > 0
    table = Table(tid, title, [bs, ba], ok_speed and effect,
                 f"peak speeds of the smooth laws within {SMOOTH_SPEED_TOL_PCT:g} %: {'yes' if ok_speed else 'no'}; "
                 f"actual accelerations above the desired ones on every run: {'yes' if effect else 'no'}; "
                 "trapezoid speeds differ (vibration, see notes)",
                 f"{SMOOTH_SPEED_TOL_PCT:g} % on the peak speeds of the 7th-degree polynomial and bang-bang laws",
                 notes, ["fig_4_3"] if study == "set1" else ["fig_4_10"], partial=True)
    return _completeness(table, smooth_cells, ok_speed_present and effect)


def _torque_block(idx, study, paths, ref):
    torque = _sim(idx, study, lambda j: max(j["max_torque_nm"]))
    return torque, _block("peak torque (max over joints)", "N m", paths, torque, ref["torque"])


def table_results(idx: Index, tid: str, study: str) -> Table:
    ref = reference()[f"table_4_{tid.split('.')[1]}"]
    paths = SET_PATHS[study]
    title = f"Peak torque, RMS acceleration error (eq. 4.1), max deflection, {SET_TITLES[study]}"
    torque, bt = _torque_block(idx, study, paths, ref)
    if not _have(torque):
        return _missing(tid, title, f"{study} simulate")
    rms = _sim(idx, study, "rms_accel_error_m_s2")
    defl = _sim(idx, study, "max_deflection_m", MM)
    blocks = [bt, _block("RMS acceleration error", "m/s^2", paths, rms, ref["rms_accel_error"]),
              _block("max elastic deflection max|q_e|", "mm", paths, defl, ref["max_deflection"])]
    if "total_path_length" in ref:
        lengths = [e.art.json.get("total_length_m") if (e := idx.one("profile", path=p)) else None for p in paths]
        blocks.insert(0, Block("total path length", "m", ["(all laws)"], [PATH_NAMES[p] for p in paths],
                               [[Cell(v, t) for v, t in zip(lengths, ref["total_path_length"])]]))
    rank_ok = []
    for j in range(len(paths)):
        ours = [torque[i][j] for i in range(4)]
        th = [ref["torque"][i][j] for i in range(4)]
        if None not in ours:
            rank_ok.append(list(np.argsort(ours)) == list(np.argsort(th)))
    swaps = []
    for j, p in enumerate(paths):
        ours = [torque[i][j] for i in range(4)]
        th = [ref["torque"][i][j] for i in range(4)]
        if None in ours:
            continue
        for a in range(4):
            for b in range(a + 1, 4):
                if (ours[a] - ours[b]) * (th[a] - th[b]) < 0:
                    swaps.append(f"{PATH_NAMES[p]}: {PROFILE_NAMES[PROFILES[a]]} / {PROFILE_NAMES[PROFILES[b]]} "
                                 f"(ours {ours[a]:.1f} / {ours[b]:.1f}, thesis {th[a]:.1f} / {th[b]:.1f} N m)")
    top = all(torque[3][j] is not None and torque[3][j] == max(torque[i][j] for i in range(4))
              for j in range(len(paths)))
    t_flat = [v for r in torque for v in r if v is not None]
    d_flat = [v for r in defl for v in r if v is not None]
    rho = _spearman(t_flat, d_flat)
    notes = [f"Profile ranking of the peak torque equal to the thesis's on {sum(rank_ok)} of {len(rank_ok)} paths.",
             f"Peak deflection rises with peak torque: Spearman rank correlation {rho:.2f} over the "
             f"{len(t_flat)} runs (the thesis's deflection/torque ratio is nearly constant).",
             "Torque cells deviating by more than 25 %: " + ("; ".join(_big_deviations(bt, 25.0)) or "none") + ".",
             f"The 1/8 trapezoid needs the highest torque on every path: {'yes' if top else 'no'} (thesis: yes)."
             + (" Pairs of laws ranked the other way round: " + "; ".join(swaps) + ". The peak torque is the "
                "rigid-body torque plus the vibration torque set off at the law's jumps; where two laws are "
                "within a few tens of percent of each other, the larger vibration after a jump in our model "
                "(Tables 4.3/4.7 notes, test_dynamics step response) reorders them." if swaps else ""),
             TORQUE_CAUSES,
             "RMS acceleration error: eq. 4.1 over 0..t_f on our time grid (uniform 50 us plus both limits at "
             "each jump of the desired acceleration). Ours is 2-5 times the thesis's. Its spectrum is that of "
             "the first mode: a jump J of the desired jerk (where the blend meets the traverse, the curvature "
             "derivative of the Lamé and polar blends jumps) sets off an acceleration vibration of amplitude "
             "J / omega_1, a jump dA of the acceleration (bang-bang, trapezoids) one of about dA; for the "
             "7th-degree polynomial on the Lamé path of set 1, J is about 1.1e4 m/s^3 at the junction and the "
             "error jumps there by about 14 m/s^2, as the closed form says. The thesis's terminal accelerations "
             "(Table 4.2, 0.3-0.5 m/s^2 for the polynomial) imply a far smaller vibration than its own inputs "
             "give; its 10 MHz Simulink model is not available to find why."]
    if study == "set1":
        better = [rms[0][j] < rms[3][j] for j in range(3) if rms[0][j] is not None and rms[3][j] is not None]
        notes.insert(2, f"7th-degree polynomial below the 1/8 trapezoid in RMS acceleration error on "
                        f"{sum(better)} of {len(better)} paths (thesis: on every path).")
    good = all(rank_ok) and rho > 0.8
    return Table(tid, title, blocks, None,
                 f"qualitative: torque ranking across profiles {'reproduced' if all(rank_ok) else 'partly reproduced'}"
                 f", deflection rises with torque (rho = {rho:.2f}); magnitudes differ (see notes)"
                 if good else "qualitative: see notes", "", notes,
                 {"set1": ["fig_4_4", "fig_4_5", "fig_4_6", "fig_4_7"], "set2": ["fig_4_11", "fig_4_12", "fig_4_13", "fig_4_14"],
                  "set3": ["fig_4_16", "fig_4_17"], "set4": ["fig_4_18"]}[study])


def table_residual(idx: Index, tid: str, study: str) -> Table:
    ref = reference()[f"table_4_{tid.split('.')[1]}"]
    paths = SET_PATHS[study]
    title = f"Residual error norms over the settle window, {SET_TITLES[study]}"
    pos = _sim(idx, study, "residual_position_m", MM)
    if not _have(pos):
        return _missing(tid, title, f"{study} simulate")
    vel = _sim(idx, study, "residual_velocity_m_s")
    acc = _sim(idx, study, "residual_accel_m_s2")
    blocks = [_block("residual position", "mm", paths, pos, ref["position"]),
              _block("residual velocity", "m/s", paths, vel, ref["velocity"]),
              _block("residual acceleration", "m/s^2", paths, acc, ref["acceleration"])]
    notes = ["Ours: the largest norm of (actual - place point), of the actual velocity and of the actual "
             "acceleration over the settle window after t_f (simulation.hold_time), no damping. The thesis "
             "does not define its residual norms.",
             "Known defects of the printed tables: Table 4.9 repeats most of Table 4.5's clothoid and polar "
             "columns; Table 4.5 repeats cells internally and its polar positions exceed the maximum "
             "deflections of Table 4.4 tenfold (docs/thesis_account.md, thesis_reference.yaml)."]
    return Table(tid, title, blocks, False, "differs: undefined in the thesis and its printed tables are "
                 "internally inconsistent; ours are given for reference", "", notes,
                 {"set1": ["fig_4_8"], "set2": ["fig_4_15"], "set3": [], "set4": []}[study])


def _ch4():
    out = []
    for study, (term, peaks, res, resid) in {"set1": ("4.2", "4.3", "4.4", "4.5"),
                                             "set2": ("4.6", "4.7", "4.8", "4.9")}.items():
        out += [lambda idx, t=term, s=study: table_terminal(idx, t, s),
                lambda idx, t=peaks, s=study: table_peaks(idx, t, s),
                lambda idx, t=res, s=study: table_results(idx, t, s),
                lambda idx, t=resid, s=study: table_residual(idx, t, s)]
    out += [lambda idx: table_results(idx, "4.10", "set3"), lambda idx: table_residual(idx, "4.11", "set3"),
            lambda idx: table_results(idx, "4.12", "set4"), lambda idx: table_residual(idx, "4.13", "set4")]
    return out


CH4 = _ch4()
ALL_TABLES = CH2_CH3 + CH4
