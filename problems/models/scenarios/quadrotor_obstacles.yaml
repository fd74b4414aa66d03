# A 12-state quadrotor flying through obstacles (family quadrotor, problems/models/quadrotor.cpp).
# References: D. Mellinger, N. Michael, V. Kumar, IJRR 31(5), 2012 (the model); T. A. Howell,
# B. E. Jackson, Z. Manchester, "ALTRO: A Fast Solver for Constrained Trajectory Optimization",
# IROS 2019, Sec. V (the quadrotor benchmark through obstacles).
# Here: from hover at (0, 0, 1) to hover at (6, 0, 1) in 4 s past two spheres that block the
# straight line on alternate sides, rotor thrusts in [0, 3] N (hover: 1.23 N each), roll and
# pitch within +-1 rad, minimizing the thrusts' squares.
name: quadrotor_obstacles
description: "Quadrotor (12 states): hover to hover 6 m away past two spheres in 4 s"
model:
  family: quadrotor
horizon:
  knots: 41
  dt: 0.1
initial:
  p: [0, 0, 1]
goal:
  p: [6, 0, 1]
  rpy: [0, 0, 0]
  v: [0, 0, 0]
  w: [0, 0, 0]
cost:
  type: lqr_tracking
  weights: {u: 1}
bounds:
  rpy: {lower: [-1, -1, -.inf], upper: [1, 1, .inf]}
  u: [0, 3]
obstacles:
  - center: [2, 0.3, 1]
    radius: 0.4
    margin: 0.0
  - center: [4, -0.3, 1]
    radius: 0.4
    margin: 0.0
planner:
  backend: ipopt
  transcription: multiple_shooting
