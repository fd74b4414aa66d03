# Thesis Table 6.7 (Sec. 6.5.3): a single Space CoBot flies 12 m along y between
# two 1 m spheres at (-1, 3, 5) and (1, 8, 5); Q_Theta = 1000; bounds 6.2-6.7;
# NMPC W_p = W_theta = 200.  Schema: docs/scenarios.md.
name: two_obstacles
description: Single Space CoBot, 12 m along y between two obstacles (Table 6.7)
model:
  family: freeflyer
  configuration: single
  clearance_radius: 0.5
horizon:
  knots: 1001
  dt: 0.1
initial: {p: [0, 0, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
goal: {p: [0, 12, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
cost:
  type: lqr_tracking
  attitude: raw
  weights: {p: 10, v: 10, q: 1000, w: 1000, u: 100}   # Table 6.7
  terminal_factor: 10
bounds:
  u: {lower: -4000, upper: 4000, unit: rpm}   # eq. 6.2
  v: [-0.4, 0.4]                              # eq. 6.3
  w: [-0.3, 0.3]                              # eq. 6.4
  p: {lower: [-2, -1, 3], upper: [2, 15, 7]}  # eqs. 6.5-6.7
obstacles:
  - {center: [-1, 3, 5], radius: 1, margin: 0.5}   # Table 6.7
  - {center: [1, 8, 5], radius: 1, margin: 0.5}
controller:
  N: 20
  ts: 0.1
  W_p: 200             # Sec. 6.5.3
  W_theta: 200
  W_u: 1
  W_pN: 200
  W_thetaN: 200
  bounds: {u: {lower: -10000, upper: 10000, unit: rpm}}   # Sec. 6.3.1: the plan's bounds dropped, the motors' limit kept
  obstacles: true      # the NMPC keeps the barriers (the thesis's NMPC ignored obstacles),
  soft: {obstacles: {}}   # as exact-penalty soft rows (l1 1000, l2 100): a state measured inside is steered out
  obstacle_backoff: 0.004 # the NMPC's barrier 4 mm outside the true one: room for noise (docs/reliability.md)
planner:
  backend: ipopt
  transcription: multiple_shooting
simulation:            # Table 6.7 / Figs. 6.36-6.40
  reference: plan
  delay: measured
