"""Chapter 3 tables from ``path``, ``profile`` and ``ik`` artefacts: blend lengths (Table 3.1),
peak task-space speed and acceleration (3.4), peak actuated joint rate and acceleration (3.5)."""

from __future__ import annotations

from ...reference import load as reference
from ..index import Index
from .base import MM, Block, Cell, Table, completeness, flat, matrix, matrix_block, not_computed, within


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
        return not_computed("3.1", title, "path")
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
    return completeness(Table("3.1", title, [block], ok,
                               "Lamé, polar and extended Lamé within 0.01 mm: " + ("yes" if ok else "no")
                               + "; clothoid rows differ for the reasons below", "0.01 mm", notes,
                               ["fig_3_5", "fig_3_6"]), exact, ok_present)


def table_3_4(idx: Index) -> Table:
    ref = reference()["table_3_4"]
    paths = ["lame", "clothoid", "polar"]
    title = "Peak task-space speed and acceleration, t_f = 1 s"
    speed = matrix(idx, "profile", "ch3", paths, lambda e: e.art.json["max_speed_m_s"])
    acc = matrix(idx, "profile", "ch3", paths, lambda e: e.art.json["max_accel_m_s2"])
    if all(v is None for r in speed for v in r):
        return not_computed("3.4", title, "chapter 3 profile")
    bs = matrix_block("speed", "m/s", paths, speed, ref["speed"])
    ba = matrix_block("acceleration", "m/s^2", paths, acc, ref["accel"])
    lp = ["Lamé", "polar"]
    polar18 = ba.cells[3][2]
    strict = [c for c in flat(bs, lp) + flat(ba, lp) if c is not polar18]
    ok = within(strict, 0.5) and within([polar18], 1.5)
    ok_present = within(strict, 0.5, present_only=True) and within([polar18], 1.5, present_only=True)
    clo = [abs(c.deviation) for c in flat(bs, ["clothoid"]) + flat(ba, ["clothoid"]) if c.deviation is not None]
    notes = ["Speed = s' L_total, acceleration = |T s'' L_total + kappa N (s' L_total)^2|, both found "
             "analytically (refined between samples), not on the sample grid.",
             f"Clothoid column: deviations up to {max(clo):.1f} % because the thesis's clothoid length "
             "(Table 3.1, 41.333 mm) is not what exact Fresnel integrals give (41.998 mm)."
             if clo else "clothoid column not computed"]
    return completeness(Table("3.4", title, [bs, ba], ok,
                               "Lamé and polar within 0.5 % (polar 1/8 trapezoid within 1.5 %): "
                               + ("yes" if ok else "no"), "0.5 % (1.5 % polar 1/8)", notes,
                               ["fig_3_7", "fig_3_8", "fig_3_9", "fig_3_10"]), strict + [polar18], ok_present)


def table_3_5(idx: Index) -> Table:
    ref = reference()["table_3_5"]
    paths = ["lame", "clothoid", "polar"]
    title = "Peak actuated joint rate and acceleration, t_f = 1 s (rigid IK)"
    rate = matrix(idx, "ik", "ch3", paths, lambda e: max(e.art.json["max_joint_rate_rad_s"]))
    acc = matrix(idx, "ik", "ch3", paths, lambda e: max(e.art.json["max_joint_accel_rad_s2"]))
    if all(v is None for r in rate for v in r):
        return not_computed("3.5", title, "chapter 3 ik")
    notes = ["docs/thesis_account.md: no reachable placement of the cycle with the Table 2.2 geometry gives a peak "
             "joint rate below 1.38 rad/s, while the table lists 0.84 rad/s (a 0.84 m/s end effector on a "
             "0.24 m proximal link already needs about 3.5 rad/s). The table cannot be reproduced and was "
             "not tuned to. The profile ranking of the accelerations (1/8 > poly7 > 1/4 > bang-bang) and "
             "the path ranking of the rates (Lamé > clothoid > polar) agree with the thesis."]
    return Table("3.5", title, [matrix_block("joint rate", "rad/s", paths, rate, ref["rate"]),
                                matrix_block("joint acceleration", "rad/s^2", paths, acc, ref["accel"])],
                 False, "not reproducible with the thesis geometry (see note)", "", notes,
                 ["fig_3_11", "fig_3_12", "fig_3_13", "fig_3_14", "fig_3_15", "fig_3_16"])
