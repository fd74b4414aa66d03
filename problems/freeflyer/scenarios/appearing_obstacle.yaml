# An obstacle that appears (issue 17: obstacles with `from` / `until`): the
# `online_obstacle` flight with its sphere moved to (0, 6, 5) and absent until
# t = 8 s, when the vehicle (planned at t = 0 with a free path) is 2.2 m along and
# flying at full speed towards it.  The planner re-plans when it appears (trigger
# obstacle); the NMPC's barrier exists from its stage at t = 8 s on, so it brakes
# at most 2 s (N ts) before.  Schema: docs/scenarios.md.
name: appearing_obstacle
description: Single Space CoBot, 10 m along y; a sphere appears on its path at t = 8 s; re-planned in flight
model:
  family: freeflyer
  configuration: single
  clearance_radius: 0.5   # r_clear, Sec. 6.5.1
horizon:                # the problem each plan solves: arrival at (knots - 1) dt = 100 s
  knots: 1001
  dt: 0.1
initial: {p: [0, 0, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
goal: {p: [0, 10, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
cost:
  type: lqr_tracking
  attitude: raw
  weights: {p: 10, v: 10, q: 400, w: 400, u: 100}   # Table 6.5
  terminal_factor: 10
bounds:
  u: {lower: -4000, upper: 4000, unit: rpm}   # eq. 6.2
  v: [-0.4, 0.4]                              # eq. 6.3
  w: [-0.3, 0.3]                              # eq. 6.4
  p: {lower: [-2, -1, 3], upper: [2, 15, 7]}  # eqs. 6.5-6.7
obstacles:
  - {center: [0, 6, 5], radius: 1, margin: 0.5, from: 8}   # not there until t = 8 s
controller:
  N: 20
  ts: 0.1
  W_p: 20
  W_theta: 20
  W_u: 1
  W_pN: 20
  W_thetaN: 20
  bounds: {u: {lower: -10000, upper: 10000, unit: rpm}}   # Sec. 6.3.1
  obstacles: true
  soft: {obstacles: {}}
  obstacle_backoff: 0.004
planner:
  backend: altro
simulation:
  reference: online
  online: {backend: altro, dt: 0.5, period_s: 5, deviation_p: 0.25, obstacle_shift: 0.25, min_horizon_s: 10}
  delay: measured
