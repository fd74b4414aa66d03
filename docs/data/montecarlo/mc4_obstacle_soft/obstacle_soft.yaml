# Thesis Table 6.5 (Sec. 6.5.1): a single Space CoBot flies 10 m along y past a
# 1 m sphere at (0, 5, 5) (margin 0.5 m, r_clear 0.5 m: barrier radius 2 m, eq. 6.12
# with its sign corrected), bounds 6.2-6.7.  Schema: docs/scenarios.md.
name: obstacle
description: Single Space CoBot, 10 m along y around one obstacle (Table 6.5)
model:
  family: freeflyer
  configuration: single
  clearance_radius: 0.5   # r_clear, Sec. 6.5.1
horizon:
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
  bounds: {u: {lower: -10000, upper: 10000, unit: rpm}}   # Sec. 6.3.1: the plan's bounds dropped, the motors' limit kept
  obstacles: true      # the NMPC keeps the barriers (the thesis's NMPC ignored obstacles),
  soft: {obstacles: {}}   # as exact-penalty soft rows (l1 1000, l2 100): a state measured inside is steered out
  obstacle_backoff: 0.004 # the NMPC's barrier 4 mm outside the true one: room for noise (docs/reliability.md)
planner:
  backend: ipopt
  transcription: multiple_shooting
simulation:            # Table 6.5 / Figs. 6.22-6.27 (the default of `ocplab run`)
  reference: plan
  delay: measured
