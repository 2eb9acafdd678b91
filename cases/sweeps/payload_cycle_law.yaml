# Payload x cycle time x motion law on simulation set 2 (6 kg, t_f = 0.43 s): 5 x 4 x 3 = 60 cases.
#   adeptsim sweep cases/sweeps/payload_cycle_law.yaml --plot payload profile.cycle_time max_deflection_m
base: ../thesis/set2.yaml
stage: simulate
grid:
  payload: [0.1, 1.5, 3.0, 4.5, 6.0]
  profile.cycle_time: [0.3, 0.35, 0.43, 0.5]
  profile.law: [poly7, bangbang, trapezoid]
