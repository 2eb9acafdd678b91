# Simulation set 4 (section 4.4, Tables 4.12-4.13): set 2 with extended blends (matrix.sh: lame_ext e = 175 mm, clothoid_ext e = 44 mm).
name: set4
robot:
  base_offset: 0.1
  proximal: {length: 0.24, diameter: 0.035, n_modes: 3}
  distal: {length: 0.38079, diameter: 0.035, n_modes: 3}
  density: 2710.0
  youngs_modulus: 70.0e9
  working_mode: [1, -1]
gravity: [0.0, 9.81]
payload: 6.0
path:
  pick: [-0.175, 0.325]
  lift: 0.025
  traverse: 0.35
  blend: {type: lame, d: 0.025, e: 0.025, degree: 3}
profile: {law: poly7, cycle_time: 0.43}
sampling: {rate: 20000.0}
