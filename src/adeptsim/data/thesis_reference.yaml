# Values printed in the thesis (../shared/thesis/thesis.txt), transcribed once, used ONLY to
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
  clothoid: 41.333            # NOTES.md: exact Fresnel integrals give 41.998
  polar: 41.106
  extended_lame: 59.307       # d = 25, e = 44.5 mm
  extended_clothoid: 57.015   # NOTES.md: e = 44.5 mm exceeds the ratio limit (~44.2 mm)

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
