# Values printed in the thesis (errata and inferred inputs: docs/thesis_account.md), transcribed once, used ONLY to
# compare against computed values (tests and the report).  Never import these as results.
# Units as printed in the thesis table unless a key says otherwise; each block names its unit.

table_2_3:   # Natural frequencies [Hz] at end-effector positions [m], no tool mass
  unit: Hz
  points: [[0.5, 0.1], [0.4, 0.2], [0.35, 0.3], [0.3, 0.4], [0.2, 0.5], [0.0, 0.6]]
  amm: [[116.61, 210.68, 1877.3], [136.13, 157.27, 1921.1], [134.85, 156.07, 1923.2],
        [127.86, 168.02, 1917.2], [124.2, 183.25, 1908.1], [140.64, 226.67, 1775.4]]
  fea: [[115.32, 206.51, 1879.5], [134.59, 156.19, 1833.4], [133.42, 153.03, 1833.7],
        [126.42, 166.93, 1806.2], [122.51, 182.06, 1757.6], [136.41, 219.80, 1890.2]]

table_2_5:   # Static deflection (dx, dy) [um] of the end effector under Fx = 100 N
  unit: um
  load_n: [100.0, 0.0]
  points: [[0.5, 0.1], [0.4, 0.2], [0.35, 0.3], [0.3, 0.4], [0.2, 0.5], [0.0, 0.6]]
  amm: [[15.082, -14.053], [68.452, -21.306], [75.714, -21.099], [79.073, -34.036],
        [95.935, -39.097], [73.49, 0.00277]]
  fea: [[15.441, -14.366], [68.6531, -21.362], [75.935, -21.130], [79.374, -34.061],
        [96.3735, -39.112], [75.236, 7.0e-12]]

table_2_6:   # Static deflection (dx, dy) [um] of the end effector under Fy = 100 N
  unit: um
  load_n: [0.0, 100.0]
  points: [[0.5, 0.1], [0.4, 0.2], [0.35, 0.3], [0.3, 0.4], [0.2, 0.5], [0.0, 0.6]]
  amm: [[-14.077, 165.79], [-21.283, 90.899], [-21.077, 85.745], [-34.028, 82.869],
        [-39.1, 58.585], [0.00039, 8.2982]]
  fea: [[-14.366, 166.347], [-21.362, 91.15], [-21.130, 85.924], [-34.061, 83.012],
        [-39.112, 58.736], [0.0653, 8.4985]]

table_3_1:   # Blend length of one corner [mm], d = e = 25 mm unless stated
  unit: mm
  lame: 42.156
  clothoid: 41.333            # docs/thesis_account.md: exact Fresnel integrals give 41.998
  polar: 41.106
  extended_lame: 59.307       # d = 25, e = 44.5 mm
  extended_clothoid: 57.015   # docs/thesis_account.md: e = 44.5 mm exceeds the ratio limit (44.488 mm)

# Tables 3.4 and 3.5: t_f = 1 s, rows = motion profiles, columns = paths.
profiles: [poly7, bangbang, trapezoid_1_4, trapezoid_1_8]
paths: [lame, clothoid, polar]

table_3_4:   # Peak task-space speed [m/s] and acceleration [m/s^2] at t_f = 1 s
  speed: [[0.84068, 0.83347, 0.83608], [0.76753, 0.76095, 0.76333],
          [0.51242, 0.50802, 0.50962], [0.43921, 0.43545, 0.43681]]
  accel: [[7.7818, 7.3686, 7.0384], [5.1687, 4.7268, 4.4662],
          [6.8895, 6.2916, 5.9544], [11.8115, 10.7638, 10.0453]]

table_3_5:   # Peak actuated joint rate [rad/s] and acceleration [rad/s^2] at t_f = 1 s
  rate: [[0.84045, 0.8157, 0.75216], [0.75156, 0.73162, 0.68131],
         [0.86783, 0.8448, 0.78669], [1.1363, 1.1061, 1.0300]]
  accel: [[25.0858, 25.3279, 21.2023], [16.4343, 16.4834, 13.7179],
          [21.8879, 21.9759, 18.1215], [37.432, 37.6681, 30.9457]]

# ---------------------------------------------------------------- chapter 4
# Reference values transcribed from thesis chapter 4 (Simulation), Tables 4.1-4.13,
# of the thesis's text. Numbers are as printed, in the
# units printed (see each table's `unit`/`units` key). Defects are recorded as comments;
# no printed number has been "corrected" except where a row was garbled (commented).
#
# Row order of every per-profile table: [poly7, bangbang, trapezoid_1_4, trapezoid_1_8]
# Column order: the table's `paths:` key.
#
# Simulation sets (section headings, conclusion table at lines ~2011-2014):
#   set 1: payload 0.1 kg, t_f = 0.3 s,   d = e = 25 mm          -> Tables 4.2-4.5
#   set 2: payload 6 kg,   t_f = 0.43 s,  d = e = 25 mm          -> Tables 4.6-4.9
#   set 3: payload 6 kg,   t_f = 0.215 s, d = e = 25 mm          -> Tables 4.10-4.11
#   set 4: payload 6 kg,   t_f = 0.43 s,  extended curves        -> Tables 4.12-4.13
#     extended Lame: d = 25 mm, e = 175 mm (conclusion, line 2014; the section 4.4 text
#     says e = 125 mm, but Table 4.12's total length 0.3687 m needs e = 175 mm, which
#     leaves no straight traverse; e = 125 mm would give 0.3712 m; see docs/thesis_account.md)
#     extended clothoid: d = 25 mm, e = 44 mm
#
# Several captions are wrong (Tables 4.4 and 4.8 are captioned "Task space velocity and
# acceleration comparison" but hold torque / RMS acceleration error / max deflection;
# Table 4.11 repeats Table 4.9's caption). Tables are keyed by number and content.

table_4_1:   # Adept cycle times and payloads (Adept Cycle (Std.) - Sustained)
  cycle: [25, 305, 25]   # mm, as printed "25/305/25"; footnote 3 (line 56) and section 3.1
                         # give 25/350/25, and the path lengths of Tables 4.12/4.13 need
                         # L = 350 mm. 305 is a typo.
  columns: [payload, t_f]
  units: [kg, s]
  rows: [[0.1, 0.30], [1.0, 0.36], [2.0, 0.37], [4.0, 0.41], [6.0, 0.43]]

table_4_2:   # Terminal end-effector state at t_f = 0.3 s, 100 g (averaged per motion profile)
  # Header garbled in the text: velocity unit printed "m[m/s]", xddot header printed "<i>x</i>".
  # Caption prints "t_f = 0.3" without unit.
  set: 1
  columns: [x_rel, y_rel, xdot, ydot, xddot, yddot]
  units: [mm, mm, m/s, m/s, m/s^2, m/s^2]
  rows:
    - [-0.00349, -0.01559, 0.00074, 0.00081, 0.4998, 0.3127]
    - [0.00068, 0.00746, 0.00042, 0.00589, 0.3998, -16.626]
    - [0.00184, 0.01573, -0.00065, 0.00647, 0.6456, -22.756]
    - [0.00671, 0.04156, -0.00559, 0.00698, 0.37523, -41.73167]

table_4_3:   # Peak task-space speed and acceleration of the simulated motion, set 1
  # 1/8 row label garbled in the text ("\frac{\hat{1}}{8}").
  # Speeds match the desired trajectory (e.g. 35/16 * 0.3843 m / 0.3 s = 2.80 m/s);
  # accelerations are those of the elastic motion (above the desired ones; docs/thesis_account.md).
  set: 1
  paths: [lame, clothoid, polar]
  units: {speed: m/s, accel: m/s^2}
  speed:       # m/s
    - [2.8032, 2.8010, 2.7881]
    - [2.5689, 2.5668, 2.5549]
    - [1.7259, 1.726, 1.714]
    - [1.5130, 1.5028, 1.5123]
  accel:       # m/s^2
    - [88.652, 90.736, 89.602]
    - [59.677, 61.849, 53.019]
    - [79.671, 83.456, 71.594]
    - [154.65, 146.94, 128.40]

table_4_4:   # Peak joint torque, RMS acceleration error (eq. 4.1), max elastic deflection, set 1
  # CAPTION WRONG: printed caption is "Task space velocity and acceleration comparison of
  # generated trajectories"; content is torque / RMS acceleration error / max deflection.
  # Observation (not a correction): max_deflection / torque = 1.290 +/- 0.002 um/(N m) in
  # every cell, i.e. the deflection is proportional to the peak torque (cf. conclusion item 2).
  set: 1
  paths: [lame, clothoid, polar]
  units: {torque: N m, rms_accel_error: m/s^2, max_deflection: mm}
  torque:            # N m
    - [33.6384, 32.737, 33.0867]
    - [23.9012, 23.1011, 22.3707]
    - [30.6662, 29.4722, 28.56]
    - [51.3054, 45.9056, 47.4447]
  rms_accel_error:   # m/s^2
    - [3.3563, 3.8525, 6.2169]
    - [5.2095, 5.3852, 5.7002]
    - [5.2813, 5.6053, 5.9695]
    - [9.8592, 8.7226, 9.5968]
  max_deflection:    # mm
    - [0.04339, 0.04223, 0.04269]
    - [0.03082, 0.02979, 0.02885]
    - [0.03957, 0.03802, 0.03684]
    - [0.0663, 0.05931, 0.06134]

table_4_5:   # Residual norms at end-effector end points, set 1
  # SUSPECT (internal repeats): several cells recur elsewhere in this same table:
  #   acceleration lame poly7 0.5573 = position polar bangbang 0.5573;
  #   acceleration lame bangbang 0.4973 = velocity polar poly7 0.4973;
  #   acceleration lame 1/4 0.8352 = velocity polar 1/8 0.8352;
  #   acceleration polar bangbang 1.0716 = velocity polar bangbang 1.0716;
  #   acceleration rows poly7 and 1/4 are identical in clothoid/polar (0.0045, 1.3193).
  # The polar position values (0.29-0.94 mm) also exceed the max deflections of Table 4.4
  # (< 0.07 mm) by an order of magnitude. Treat this table as low-confidence.
  # Most of this table is repeated in Table 4.9 (see there).
  set: 1
  paths: [lame, clothoid, polar]
  units: {position: mm, velocity: m/s, acceleration: m/s^2}
  position:       # mm
    - [0.0157, 0.0009, 0.3109]
    - [0.0078, 0.0007, 0.5573]
    - [0.0160, 0.0017, 0.9366]
    - [0.0439, 0.0049, 0.2872]
  velocity:       # m/s
    - [0.0009, 0.0053, 0.4973]
    - [0.0049, 0.0050, 1.0716]
    - [0.0055, 0.0055, 0.2611]
    - [0.0087, 0.0062, 0.8352]
  acceleration:   # m/s^2
    - [0.5573, 0.0045, 1.3193]
    - [0.4973, 0.0050, 1.0716]
    - [0.8352, 0.0045, 1.3193]
    - [1.8212, 0.0083, 3.0404]

table_4_6:   # Averaged terminal end-effector state at t_f = 0.43 s, 6000 g (per motion profile)
  # The text says "the results are averaged according to the various geometric paths",
  # but the rows are motion profiles (as in Table 4.2). xddot header garbled ("<i>x</i>").
  set: 2
  columns: [x_rel, y_rel, xdot, ydot, xddot, yddot]
  units: [mm, mm, m/s, m/s, m/s^2, m/s^2]
  rows:
    - [-0.00299, -0.04231, -0.00256, -0.00102, -1.1090, -2.9313]
    - [-0.00944, -0.02703, 0.00801, 0.00685, 0.6245, -5.7937]
    - [0.01330, 0.01512, 0.01400, 0.00966, -1.793, -12.188]
    - [-0.09179, -0.01427, 0.01707, 0.02793, 15.75267, -11.109]

table_4_7:   # Peak task-space speed and acceleration of the simulated motion, set 2
  # LABEL DEFECT: the last row is printed "1/2 Trapezoidal" but is the 1/8 trapezoid
  # (a 1/2 trapezoid is the bang-bang profile, peak speed 2 L/t_f = 1.79 m/s; 1.0761 m/s
  # is 0.71 x Table 4.3's 1/8 row, like the other rows' ratio of ~0.70 = 0.3/0.43).
  set: 2
  paths: [lame, clothoid, polar]
  units: {speed: m/s, accel: m/s^2}
  speed:       # m/s
    - [1.9581, 1.9571, 1.9504]
    - [1.7962, 1.7943, 1.787]
    - [1.2185, 1.2154, 1.2256]
    - [1.0761, 1.074, 1.076]     # printed as "1/2 Trapezoidal"; is trapezoid_1_8
  accel:       # m/s^2
    - [48.476, 47.094, 50.31]
    - [32.551, 31.308, 31.939]
    - [47.465, 46.194, 45.352]
    - [82.574, 82.159, 74.896]   # printed as "1/2 Trapezoidal"; is trapezoid_1_8

table_4_8:   # Peak joint torque, RMS acceleration error, max elastic deflection, set 2
  # CAPTION WRONG: printed caption is "Task space velocity and acceleration comparison of
  # generated trajectories" (same as Table 4.4); content is torque / RMS / deflection.
  # Text inconsistency: the text says the highest deflections go with the 1/4 trapezoid;
  # the table shows the 1/8 trapezoid highest.
  # Observation: max_deflection / torque = 1.317 +/- 0.001 um/(N m) in 11 of 12 cells; the
  # exception is polar 1/8 (0.13813 / 119.16 = 1.159), which would be ~0.157 mm at the
  # common ratio -> one of those two printed cells is suspect.
  # The lame and clothoid columns are repeated exactly in Table 4.12 (same simulation).
  set: 2
  paths: [lame, clothoid, polar]
  units: {torque: N m, rms_accel_error: m/s^2, max_deflection: mm}
  torque:            # N m
    - [73.634, 70.046, 71.298]
    - [56.084, 50.848, 50.734]
    - [75.208, 74.605, 62.496]
    - [125.45, 124.45, 119.16]
  rms_accel_error:   # m/s^2
    - [2.7168, 3.3724, 6.641]
    - [4.5245, 4.7786, 5.4098]
    - [6.0193, 6.3989, 8.6868]
    - [10.572, 10.731, 13.865]
  max_deflection:    # mm
    - [0.09700, 0.09226, 0.09392]
    - [0.07387, 0.06696, 0.06681]
    - [0.09911, 0.09832, 0.08233]
    - [0.16540, 0.16408, 0.13813]   # polar cell suspect (see above)

table_4_9:   # Residual error norms at end-effector end points, set 2 (6 kg, 0.43 s)
  # KNOWN DEFECT (docs/thesis_account.md): this table repeats most of Table 4.5. Cell by cell:
  #   position lame column: differs from 4.5 (only genuinely new position column);
  #   position clothoid and polar: identical to 4.5 (row 1 polar printed 0.310 vs 0.3109);
  #   velocity: all 12 cells identical to 4.5 (lame column included);
  #   acceleration lame: identical to 4.5; clothoid and polar rows poly7 and 1/8
  #   identical to 4.5; only acceleration bangbang and 1/4 in clothoid/polar differ
  #   (0.0087, 3.8472, 0.0056, 1.8212; and 1.8212 also equals 4.5's lame 1/8 value).
  # Also inconsistent with Table 4.13, whose lame/clothoid columns are the same simulation
  # (6 kg, 0.43 s, d = e = 25 mm) but print different values (e.g. lame position 0.0524
  # vs 0.9355 mm). The lame position values here (0.94-8.7 mm) are 10-50x the max
  # deflections of Table 4.8 (<= 0.165 mm). Do not use this table as a reference target.
  # GARBLED ROW: the poly7 position row is printed "0.9355 | 0.9355 0.0009 0.310 | |":
  # first cell duplicated into the second; resolved as lame 0.9355, clothoid 0.0009,
  # polar 0.310 (as printed; Table 4.5 has 0.3109, so a digit was probably lost).
  # Acceleration unit header garbled ("n/s^2]").
  set: 2
  paths: [lame, clothoid, polar]
  units: {position: mm, velocity: m/s, acceleration: m/s^2}
  position:       # mm
    - [0.9355, 0.0009, 0.310]   # garbled row resolved (see above)
    - [4.8557, 0.0007, 0.5573]
    - [5.5411, 0.0017, 0.9366]
    - [8.7118, 0.0049, 0.2872]
  velocity:       # m/s  (entire block identical to Table 4.5)
    - [0.0009, 0.0053, 0.4973]
    - [0.0049, 0.0050, 1.0716]
    - [0.0055, 0.0055, 0.2611]
    - [0.0087, 0.0062, 0.8352]
  acceleration:   # m/s^2
    - [0.5573, 0.0045, 1.3193]
    - [0.4973, 0.0087, 3.8472]
    - [0.8352, 0.0056, 1.8212]
    - [1.8212, 0.0083, 3.0404]

table_4_10:  # Peak joint torque, RMS acceleration error, max elastic deflection, set 3 (t_f = 0.215 s)
  # GARBLED ROW: the poly7 torque row is printed "422.36 | 422.36 409.52 420.02 | |":
  # the first cell is duplicated into the second; resolved as lame 422.36,
  # clothoid 409.52, polar 420.02.
  # Unlike sets 1 and 2, deflection is not proportional to torque here (ratio 0.89-1.32
  # um/(N m)), which is plausible for this strongly dynamic case.
  set: 3
  paths: [lame, clothoid, polar]
  units: {torque: N m, rms_accel_error: m/s^2, max_deflection: mm}
  torque:            # N m
    - [422.36, 409.52, 420.02]   # garbled row resolved (see above)
    - [200.69, 198.11, 210.11]
    - [366.02, 350.89, 368.43]
    - [630.69, 613.85, 627.44]
  rms_accel_error:   # m/s^2
    - [84.852, 78.239, 79.583]
    - [36.81, 36.294, 44.308]
    - [58.564, 53.32, 63.981]
    - [172.95, 161.75, 148.51]
  max_deflection:    # mm
    - [0.44778, 0.41406, 0.41328]
    - [0.26455, 0.26118, 0.21627]
    - [0.35171, 0.33231, 0.32705]
    - [0.78559, 0.73566, 0.6854]

table_4_11:  # Residual error norms at end-effector end points, set 3 (6 kg, 0.215 s)
  # CAPTION incomplete/duplicated: printed "Residual error norms at end effector end points
  # for a payload of 6kg" (same as Table 4.9, no t_f); the content is set 3 (section 4.3).
  # Position values printed with only one decimal (poly7 polar printed as "1").
  set: 3
  paths: [lame, clothoid, polar]
  units: {position: mm, velocity: m/s, acceleration: m/s^2}
  position:       # mm
    - [1.1, 1.6, 1]             # polar printed as "1"
    - [0.1, 0.6, 0.4]
    - [0.6, 1.1, 0.6]
    - [2.5, 1.7, 2.2]
  velocity:       # m/s
    - [0.057, 0.0599, 0.0339]
    - [0.0894, 0.0883, 0.1016]
    - [0.1435, 0.1365, 0.1104]
    - [0.4034, 0.3958, 0.3637]
  acceleration:   # m/s^2
    - [148.05, 136.74, 130.50]
    - [8.635, 10.771, 42.82]
    - [107.91, 94.561, 110.36]
    - [292.71, 268.61, 255.20]

table_4_12:  # Short vs extended curves: path length, peak torque, RMS accel error, max deflection, set 4
  # total_path_length is printed under "Total Path Length [mm]" but the values are in m
  # (0.3843 m = 2*25 + 350 - 4*25 + 2*42.156 mm for the Lame path). Recorded as printed,
  # unit m. Not per profile (row label "N/A"), so stored as a flat list over paths.
  # lame_ext is e = 175 mm (conclusion), not the 125 mm of the section 4.4 text; 0.3687 m
  # needs e = 175 mm (docs/thesis_account.md). clothoid_ext is e = 44 mm.
  # The lame and clothoid columns are identical to Table 4.8's (same set-2 simulation).
  # Text says the extended Lame curve is best "on all counts"; not true for 1/8 torque
  # (70.937 vs 70.39) and 1/8 deflection (0.10245 vs 0.09252).
  # Observation: deflection/torque = 1.315-1.317 um/(N m) in the extended columns except
  # lame_ext 1/8 (0.10245 / 70.937 = 1.444; ~0.0934 mm at the common ratio) -> suspect cell.
  set: 4
  paths: [lame, clothoid, lame_ext, clothoid_ext]
  units: {total_path_length: m, torque: N m, rms_accel_error: m/s^2, max_deflection: mm}
  total_path_length: [0.3843, 0.3840, 0.3687, 0.3751]   # m (header says [mm]; values are m)
  torque:            # N m
    - [73.634, 70.046, 29.145, 46.408]
    - [56.084, 50.848, 34.596, 36.402]
    - [75.208, 74.605, 39.28, 44.816]
    - [125.45, 124.45, 70.937, 70.39]
  rms_accel_error:   # m/s^2
    - [2.7168, 3.3724, 0.53046, 2.3421]
    - [4.5245, 4.7786, 3.9246, 4.0618]
    - [6.0193, 6.3989, 4.859, 5.2756]
    - [10.572, 10.731, 6.5765, 8.4488]
  max_deflection:    # mm
    - [0.09700, 0.09226, 0.03833, 0.06106]
    - [0.07387, 0.06696, 0.04556, 0.04791]
    - [0.09911, 0.09832, 0.05173, 0.05902]
    - [0.16540, 0.16408, 0.10245, 0.09252]   # lame_ext cell suspect (see above)

table_4_13:  # Short vs extended curves: path length and residual error norms at end points, set 4
  # total_path_length printed under "[mm]" but in m (same values as Table 4.12).
  # The lame/clothoid columns are the same simulation as Table 4.9's lame/clothoid
  # columns (6 kg, 0.43 s, d = e = 25 mm) but the values differ; this table is
  # consistent with Table 4.12, Table 4.9 is the defective one.
  set: 4
  paths: [lame, clothoid, lame_ext, clothoid_ext]
  units: {total_path_length: m, position: mm, velocity: m/s, acceleration: m/s^2}
  total_path_length: [0.3843, 0.3840, 0.3687, 0.3751]   # m (header says [mm]; values are m)
  position:       # mm
    - [0.0524, 0.0503, 0.0606, 0.0905]
    - [0.0219, 0.0293, 0.0125, 0.0461]
    - [0.0158, 0.0221, 0.0056, 0.0320]
    - [0.0968, 0.0919, 0.0441, 0.0659]
  velocity:       # m/s
    - [0.0014, 0.0044, 0.0005, 0.0058]
    - [0.0085, 0.0102, 0.0007, 0.0039]
    - [0.0122, 0.0130, 0.0134, 0.0138]
    - [0.0162, 0.0253, 0.0081, 0.0283]
  acceleration:   # m/s^2
    - [1.7121, 2.0211, 0.3816, 0.2521]
    - [1.6179, 2.9177, 0.2230, 0.8533]
    - [1.6563, 2.2635, 1.0501, 1.2532]
    - [18.1496, 17.4328, 8.9629, 12.2502]
