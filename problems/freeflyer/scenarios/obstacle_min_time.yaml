# Minimum-time version of `obstacle` (issue 18, docs/experiments.md): 10 m along y past the
# 1 m sphere at (0, 5, 5) (barrier radius 2 m) with the bounds of eqs. 6.2-6.7, but the
# duration T is a decision variable (horizon.free_time, 100 equal intervals of T / 100) and
# the cost is T plus a small regularization of the attitude and the rotor forces.  The
# thesis fixes 100 s.  Schema: docs/scenarios.md.
name: obstacle_min_time
description: Single Space CoBot, 10 m around one obstacle in minimum time (free horizon, Table 6.5 bounds)
model:
  family: freeflyer
  configuration: single
  clearance_radius: 0.5   # r_clear, Sec. 6.5.1
horizon:
  knots: 101
  dt: 0.2            # nominal grid: the guess T = 20 s
  free_time: {min: 1, max: 100, weight: 1}   # T in [1, 100] s, cost 1 x T [s]
initial: {p: [0, 0, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
goal: {p: [0, 10, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
cost:
  type: lqr_tracking
  attitude: raw
  weights: {p: 0, v: 0, q: 1, w: 0, u: 0.01}   # regularization only: the cost is mostly T
  terminal_factor: 0   # the goal is a terminal equality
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
