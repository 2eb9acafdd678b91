# 40 random designs: damping ratio (log-uniform), payload and law drawn with a fixed seed.
base: ../thesis/set1.yaml
stage: simulate
random:
  n: 40
  seed: 1
  space:
    simulation.damping_ratio: {low: 0.001, high: 0.05, log: true}
    payload: {low: 0.1, high: 6.0}
    profile.law: {choices: [poly7, bangbang]}
