# Example problem of `adeptsim optimize` (docs/studies.md): the fastest trajectory of
# the thesis's Adept cycle with a 6 kg payload that settles into a 20 um band, with both
# motors limited to 63 N m peak elastic torque (what the thesis's best trajectory of set 2,
# the 7th-degree law on the Lame path at t_f = 0.43 s, needs with 1 % modal damping).
name: adept_6kg
payload: 6.0
robot:
  motors: {max_torque: [63.0, 63.0], max_speed: [30.0, 30.0]}   # read by the time_optimal and elastic_optimal laws
path:
  pick: [-0.175, 0.325]
  lift: 0.025
  traverse: 0.35
  blend: {type: lame, d: 0.025, e: 0.025, degree: 3}
profile: {law: poly7, cycle_time: 0.43}
sampling: {rate: 20000.0}
simulation: {hold_time: 0.2, damping_ratio: 0.01, settle_band: 2.0e-5}
optimize:
  space:
    path.blend.type: [lame, clothoid, polar]
    path.blend.d: {low: 0.005, high: 0.025}
    path.blend.e: {low: 0.005, high: 0.175}
    path.blend.degree: {low: 2.0, high: 6.0}
    profile.law: [poly7, trapezoid, bangbang]
    profile.accel_fraction: {low: 0.05, high: 0.5}
    profile.cycle_time: {low: 0.25, high: 0.45}
  objectives: [total_time]
  constraints: {max_torque_nm: 63.0, settled: true}
  trials: 300
  seed: 0
