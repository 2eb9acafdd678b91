# Chapter 3 trajectory study (Tables 3.1, 3.4, 3.5; figures 3.5-3.16): t_f = 1 s.
# The 3 paths x 4 profiles matrix is swept by cases/thesis/matrix.sh with --set.
name: ch3
payload: 0.0
path:
  pick: [-0.175, 0.325]
  lift: 0.025
  traverse: 0.35
  blend: {type: lame, d: 0.025, e: 0.025, degree: 3}
profile: {law: poly7, cycle_time: 1.0}
sampling: {rate: 20000.0}
