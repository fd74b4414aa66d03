# The thesis's future work (Sec. 7.2): "the elimination of the dependence on offline
# trajectory generation".  The one-obstacle flight of Table 6.5 (the `obstacle`
# scenario: the same vehicle, start, goal, bounds, obstacle and NMPC) with no offline
# plan: ALTRO plans in flight from the measured state over the rest of the 100 s
# (a shrinking horizon at 0.5 s intervals, never shorter than 10 s) and re-plans every
# 5 s or when the vehicle is 0.25 m off its plan; the RTI tracks the newest finished
# plan and never waits for it.  Schema: docs/scenarios.md.
name: online_obstacle
description: Single Space CoBot, 10 m along y around one obstacle, planned in flight (no offline plan)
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
  - {center: [0, 5, 5], radius: 1, margin: 0.5}   # Table 6.5, Sec. 6.5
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
  online: {backend: altro, dt: 0.5, period_s: 5, deviation_p: 0.25, min_horizon_s: 10}
  delay: measured
