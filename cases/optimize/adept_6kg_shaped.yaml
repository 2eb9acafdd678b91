# The problem of adept_6kg.yaml with the vibration-suppression tools in the space:
# input shapers on the motion law (none = unshaped) and the jerk-limited law with its speed,
# acceleration and jerk limits (sampled only for that law).  Every key and choice is read
# from the case schema (`adeptsim schema`).  A shaped trial costs more (the shaper is tuned
# to the modes along the path), so this study is slower than adept_6kg.yaml.  The shapers act
# in task space (profile.shaper.space defaults to task; path space doubled the residual of
# poly7 + ZVD on adept_6kg.yaml and raised its peak torque by 36 %).
name: adept_6kg_shaped
payload: 6.0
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
    path.blend.d: {low: 0.015, high: 0.025}
    path.blend.e: {low: 0.025, high: 0.175}
    profile.law: [poly7, jerk_limited]
    profile.max_speed: {low: 1.5, high: 3.0}
    profile.max_accel: {low: 20.0, high: 60.0}
    profile.max_jerk: {low: 1000.0, high: 10000.0, log: true}
    profile.shaper.type: [none, zv, zvd]
    profile.cycle_time: {low: 0.3, high: 0.45}
  objectives: [total_time, max_torque]
  constraints: {max_torque_nm: 63.0, settled: true}
  trials: 100
  seed: 0
