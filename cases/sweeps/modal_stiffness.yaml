# First natural frequencies at the pick point over payload x link diameter (cheap: no trajectory).
#   adeptsim sweep cases/sweeps/modal_stiffness.yaml --plot payload robot.proximal.diameter frequencies_hz_0_0
base: ../thesis/set2.yaml
stage: modal
grid:
  payload: [0.0, 1.0, 2.0, 4.0, 6.0, 8.0]
  robot.proximal.diameter: [0.025, 0.03, 0.035, 0.04]
