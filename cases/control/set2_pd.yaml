# Closed-loop tracking of simulation set 2 (6 kg, t_f = 0.43 s; cases/thesis/set2.yaml): a PD of
# 30 Hz on each motor, sampled at 5 kHz (every 4th step of 50 us), with the rigid inverse dynamics as feedforward.
# The thesis model has no motor rotor: a stiff drive, 1 kg m^2 of rotor per motor, is assumed here
# (with none, the sampled loop is unstable: docs/control.md).  2 % modal damping.
name: set2_pd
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
simulation: {damping_ratio: 0.02}
control:
  type: pd
  bandwidth_hz: 30.0
  damping_ratio: 0.7
  feedforward: rigid
  servo_rate_hz: 5000.0
  rotor_inertia: [1.0, 1.0]
