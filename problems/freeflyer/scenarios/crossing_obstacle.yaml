# A moving obstacle (issue 17; the thesis's future work asks for obstacles "that may
# not be stationary"): the `online_obstacle` flight (10 m along y in 100 s) while a
# 1 m sphere crosses its path along x at 0.2 m/s, on the path at t = 50 s, where the
# straight flight would be.  The planner knows only where the sphere is (obstacles:
# snapshot) and re-plans when it has moved 0.25 m; the NMPC imposes its barrier where
# the sphere will be at each stage of its prediction.  Clearance is measured against
# the moving sphere.  With simulation.online.replan false the first plan (made with
# the sphere far away) is flown: docs/experiments.md shows what happens then.
name: crossing_obstacle
description: Single Space CoBot, 10 m along y while a sphere crosses its path at 0.2 m/s; re-planned in flight
model:
  family: freeflyer
  configuration: single
  clearance_radius: 0.5
horizon:
  knots: 1001
  dt: 0.1
initial: {p: [0, 0, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
goal: {p: [0, 10, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
cost:
  type: lqr_tracking
  attitude: raw
  weights: {p: 10, v: 10, q: 400, w: 400, u: 100}
  terminal_factor: 10
bounds:
  u: {lower: -4000, upper: 4000, unit: rpm}
  v: [-0.4, 0.4]
  w: [-0.3, 0.3]
  p: {lower: [-6, -1, 3], upper: [6, 15, 7]}
obstacles:
  # x = -3 + 0.2 t: at x = 0 (on the straight path, y = 5) at t = 15 s, when the
  # flight planned at t = 0 (the sphere 3 m off its path then) passes y = 5.
  - {center: [-3, 5, 5], velocity: [0.2, 0, 0], radius: 1, margin: 0.5}
controller:
  N: 20
  ts: 0.1
  W_p: 20
  W_theta: 20
  W_u: 1
  W_pN: 20
  W_thetaN: 20
  bounds: {u: {lower: -10000, upper: 10000, unit: rpm}}
  obstacles: true
  soft: {obstacles: {}}
  obstacle_backoff: 0.004
planner:
  backend: altro
simulation:
  reference: online
  online: {backend: altro, dt: 0.5, period_s: 5, deviation_p: 0.25, obstacle_shift: 0.25, min_horizon_s: 10}
  delay: measured
