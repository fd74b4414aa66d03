# Minimum-time version of `step` (issue 18, docs/experiments.md): the same 5 m step with the
# bounds of eqs. 6.2-6.7, but the duration T is a decision variable (horizon.free_time,
# 100 equal intervals of T / 100) and the cost is T plus a small regularization of the
# attitude and the rotor forces; the goal is a terminal equality as in `step`.  The
# thesis fixes 100 s.  Schema: docs/scenarios.md.
name: step_min_time
description: Single Space CoBot, 5 m step along y in minimum time (free horizon, bounds 6.2-6.7)
model:
  family: freeflyer
  configuration: single
horizon:
  knots: 101
  dt: 0.2            # nominal grid: the guess T = 20 s
  free_time: {min: 1, max: 100, weight: 1}   # T in [1, 100] s, cost 1 x T [s]
initial: {p: [0, 0, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
goal: {p: [0, 5, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
cost:
  type: lqr_tracking   # eqs. 5.36-5.39
  attitude: raw        # q - q_f on the 4 components, as the thesis's ALTRO cost
  weights: {p: 0, v: 0, q: 1, w: 0, u: 0.01}   # regularization only: the cost is mostly T
  terminal_factor: 0   # the goal is a terminal equality
bounds:
  u: {lower: -4000, upper: 4000, unit: rpm}   # eq. 6.2
  v: [-0.4, 0.4]                              # eq. 6.3 [m/s]
  w: [-0.3, 0.3]                              # eq. 6.4 [rad/s]
  p: {lower: [-2, -1, 3], upper: [2, 15, 7]}  # eqs. 6.5-6.7 [m]
controller:            # Sec. 6.3.2
  N: 20
  ts: 0.1
  W_p: 20
  W_theta: 20
  W_u: 1
  W_pN: 20
  W_thetaN: 20
  bounds: {u: {lower: -10000, upper: 10000, unit: rpm}}   # Sec. 6.3.1: the plan's bounds dropped, the motors' limit kept
  obstacles: true      # the barriers stay hard constraints (the thesis's NMPC ignored obstacles)
planner:
  backend: ipopt
  transcription: multiple_shooting
simulation:            # Table 6.3 / Figs. 6.10-6.13: track the plan on the plant
  reference: plan
  delay: measured
