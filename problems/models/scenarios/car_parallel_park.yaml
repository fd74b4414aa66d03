# Parallel park of a kinematic car (family car, problems/models/car.cpp).
# References: J.-P. Laumond (ed.), "Robot Motion Planning and Control", Springer 1998, ch. 1
# (the car-like robot); T. A. Howell, B. E. Jackson, Z. Manchester, "ALTRO: A Fast Solver for
# Constrained Trajectory Optimization", IROS 2019, Sec. V (parallel park as a benchmark).
# Here: a car of wheelbase 1 m alongside the front parked car moves 2 m back and 1 m across
# into the gap between two parked cars (circles of radius 0.5 m), at the same heading, in
# 5 s, with |speed| <= 1.5 m/s and |steer| <= 0.6 rad, minimizing the inputs' squares.
name: car_parallel_park
description: "Kinematic car: parallel park 2 m back and 1 m across between two parked cars in 5 s"
model:
  family: car
  wheelbase: 1.0
  clearance_radius: 0.5
horizon:
  knots: 51
  dt: 0.1
initial:
  p: [2, 0]
  yaw: 0
goal:
  p: [0, -1]
  yaw: 0
cost:
  type: lqr_tracking
  weights: {u: 1}
bounds:
  u: {lower: [-1.5, -0.6], upper: [1.5, 0.6]}
obstacles:
  - center: [2.2, -1.1]
    radius: 0.5
    margin: 0.0
  - center: [-2.2, -1.1]
    radius: 0.5
    margin: 0.0
planner:
  backend: ipopt
  transcription: multiple_shooting
