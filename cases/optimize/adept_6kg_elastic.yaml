# The adept_6kg problem (6 kg payload on the thesis's Adept cycle, both motors limited to
# 63 N m, settled into a 20 um band) with the elastic_optimal law: each trial solves the
# optimal control problem of the motion on the elastic model for its path, so the study
# searches only the blend.  The first trial is elastic_optimal on the path below (Lame,
# d = e = 25 mm), so the best design found is never slower than that.
#
#   adeptsim optimize cases/optimize/adept_6kg_elastic.yaml
#   python bench/bench_optimize.py --only elastic
name: adept_6kg_elastic
payload: 6.0
robot:
  motors: {max_torque: [63.0, 63.0], max_speed: [30.0, 30.0]}   # the limits elastic_optimal designs for
path:
  pick: [-0.175, 0.325]
  lift: 0.025
  traverse: 0.35
  blend: {type: lame, d: 0.025, e: 0.025, degree: 3}
# elastic_optimal with objective time finds its own (shortest) cycle time; cycle_time is
# used only by the thesis's twelve reference trajectories drawn in the figures (their t_f).
# profile.ocp_intervals is left at its default, 150: a trial then takes 15-30 s on a 2-core
# machine (50 intervals: about 8 s), and fewer intervals give a slower law (on this path a
# t_f of 0.261 s at 50 against 0.250 s at 150), so the study would find slower designs.
profile: {law: elastic_optimal, cycle_time: 0.43}
sampling: {rate: 20000.0}
simulation: {hold_time: 0.2, damping_ratio: 0.01, settle_band: 2.0e-5}
optimize:
  space:
    path.blend.type: [lame, clothoid, polar]
    path.blend.d: {low: 0.005, high: 0.025}
    path.blend.e: {low: 0.005, high: 0.175}
    path.blend.degree: {low: 2.0, high: 6.0}
    profile.law: [elastic_optimal]
  objectives: [total_time]
  constraints: {max_torque_nm: 63.0, settled: true}
  trials: 40
  seed: 0
