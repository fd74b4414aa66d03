# The planar air-bearing free-flyer (family planar, problems/models/planar.cpp):
# a rest-to-rest move across the table with a quarter turn, around a post.
# It exists to show that a model family plugs into every backend unchanged.
name: planar_slalom
description: "Air-bearing table: (0, 0, 0) to (2, 1, 90 deg) around a post, push-only thrusters"
model:
  family: planar
  mass: 10.0
  inertia: 0.25
  friction: 0.5
  clearance_radius: 0.3
horizon:
  knots: 201
  dt: 0.1
initial:
  p: [0, 0]
  yaw: 0
goal:
  p: [2, 1]
  yaw: 1.5707963267948966
  v: [0, 0]
  yaw_rate: 0
cost:
  type: lqr_tracking
  weights: {p: 10, yaw: 10, v: 10, yaw_rate: 10, u: 1}
bounds:
  u: [0, 0.5]
obstacles:
  - center: [1.0, 0.6]
    radius: 0.2
    margin: 0.1
planner:
  backend: ipopt
  transcription: multiple_shooting
