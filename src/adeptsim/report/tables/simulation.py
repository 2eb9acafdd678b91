"""Chapter 4 tables from the ``simulate`` artefacts of simulation sets 1-4: terminal state
(Tables 4.2, 4.6), peak speed and acceleration (4.3, 4.7), peak torque, RMS acceleration error
and deflection (4.4, 4.8, 4.10, 4.12) and residual error norms (4.5, 4.9, 4.11, 4.13)."""

from __future__ import annotations

import numpy as np

from ...reference import load as reference
from ..index import PATH_NAMES, PROFILE_NAMES, PROFILES, Index
from .base import MM, Block, Cell, Table, completeness, flat, matrix, matrix_block, not_computed, too_few, within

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

    return matrix(idx, "simulate", study, paths, get)


def _have(m) -> bool:
    return any(v is not None for r in m for v in r)


#: Fewest pairs a rank correlation is computed on.
MIN_RANK_PAIRS = 3


def _spearman(x, y) -> float | None:
    """Spearman's rank correlation of the finite pairs, None below ``MIN_RANK_PAIRS`` pairs."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < MIN_RANK_PAIRS:
        return None
    rx, ry = np.argsort(np.argsort(x[ok])), np.argsort(np.argsort(y[ok]))
    return float(np.corrcoef(rx, ry)[0, 1])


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
        return not_computed(tid, title, f"{study} simulate")
    block = Block("terminal state (actual - desired)", "see columns", rows, cols, cells)
    pos = [c for row in cells for c in row[:2] if c.ours is not None]
    order = [abs(c.ours) < 10 * max(abs(c.thesis), 1e-3) and abs(c.thesis) < 10 * max(abs(c.ours), 1e-3)
             for c in pos]
    notes = ["The terminal state samples the residual vibration at one instant, so its sign and size depend "
             "on the phase of the vibration at t_f (a fraction of a period of f1 changes it completely); "
             "only the order of magnitude is comparable.",
             f"Position errors within a factor 10 of the thesis's (or both below 1 um): {sum(order)} of {len(order)}."]
    return too_few(Table(tid, title, [block], None, "qualitative: micrometre-level terminal position errors in "
                         "both, phase-sensitive details differ", "", notes), [row[0] for row in cells])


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
        return not_computed(tid, title, f"{study} simulate")
    bs = matrix_block("peak speed", "m/s", paths, speed, ref["speed"])
    ba = matrix_block("peak acceleration", "m/s^2", paths, acc, ref["accel"])
    speed_des = _sim(idx, study, "max_speed_desired_m_s")
    smooth = [i for i, p in enumerate(PROFILES) if p in SMOOTH_SPEED_LAWS]
    smooth_cells = [c for i in smooth for c in bs.cells[i]]
    ok_speed = within(smooth_cells, SMOOTH_SPEED_TOL_PCT)
    ok_speed_present = within(smooth_cells, SMOOTH_SPEED_TOL_PCT, present_only=True)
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
    return completeness(table, smooth_cells, ok_speed_present and effect)


def _torque_block(idx, study, paths, ref):
    torque = _sim(idx, study, lambda j: max(j["max_torque_nm"]))
    return torque, matrix_block("peak torque (max over joints)", "N m", paths, torque, ref["torque"])


def table_results(idx: Index, tid: str, study: str) -> Table:
    ref = reference()[f"table_4_{tid.split('.')[1]}"]
    paths = SET_PATHS[study]
    title = f"Peak torque, RMS acceleration error (eq. 4.1), max deflection, {SET_TITLES[study]}"
    torque, bt = _torque_block(idx, study, paths, ref)
    if not _have(torque):
        return not_computed(tid, title, f"{study} simulate")
    rms = _sim(idx, study, "rms_accel_error_m_s2")
    defl = _sim(idx, study, "max_deflection_m", MM)
    blocks = [bt, matrix_block("RMS acceleration error", "m/s^2", paths, rms, ref["rms_accel_error"]),
              matrix_block("max elastic deflection max|q_e|", "mm", paths, defl, ref["max_deflection"])]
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
             (f"Peak deflection rises with peak torque: Spearman rank correlation {rho:.2f} over the "
              f"{len(t_flat)} runs (the thesis's deflection/torque ratio is nearly constant)." if rho is not None else
              f"Peak deflection against peak torque: {len(t_flat)} runs, too few for a rank correlation "
              f"(at least {MIN_RANK_PAIRS})."),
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
    good = all(rank_ok) and rho is not None and rho > 0.8
    return too_few(Table(tid, title, blocks, None,
                 f"qualitative: torque ranking across profiles {'reproduced' if all(rank_ok) else 'partly reproduced'}"
                 f", deflection rises with torque (rho = {rho:.2f}); magnitudes differ (see notes)"
                 if good else "qualitative: see notes", "", notes,
                 {"set1": ["fig_4_4", "fig_4_5", "fig_4_6", "fig_4_7"], "set2": ["fig_4_11", "fig_4_12", "fig_4_13", "fig_4_14"],
                  "set3": ["fig_4_16", "fig_4_17"], "set4": ["fig_4_18"]}[study]), flat(bt))


def table_residual(idx: Index, tid: str, study: str) -> Table:
    ref = reference()[f"table_4_{tid.split('.')[1]}"]
    paths = SET_PATHS[study]
    title = f"Residual error norms over the settle window, {SET_TITLES[study]}"
    pos = _sim(idx, study, "residual_position_m", MM)
    if not _have(pos):
        return not_computed(tid, title, f"{study} simulate")
    vel = _sim(idx, study, "residual_velocity_m_s")
    acc = _sim(idx, study, "residual_accel_m_s2")
    blocks = [matrix_block("residual position", "mm", paths, pos, ref["position"]),
              matrix_block("residual velocity", "m/s", paths, vel, ref["velocity"]),
              matrix_block("residual acceleration", "m/s^2", paths, acc, ref["acceleration"])]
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
