# Thesis Table 6.1, row 1 ("Unconstrained"): the step of Table 6.3 without state
# or control bounds and without obstacles; the terminal state is still a goal
# equality (eq. 5.40).  Schema: docs/scenarios.md.
name: step_unconstrained
description: Single Space CoBot, 5 m step along y, no bounds (Table 6.1 row 1, data of Table 6.3)
model:
  family: freeflyer
  configuration: single
horizon:
  knots: 1001          # Table 6.2
  dt: 0.1
initial: {p: [0, 0, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
goal: {p: [0, 5, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
cost:
  type: lqr_tracking
  attitude: raw
  weights: {p: 10, v: 10, q: 400, w: 400, u: 100}   # Table 6.3
  terminal_factor: 10
controller:            # Sec. 6.3.2
  N: 20
  ts: 0.1
  W_p: 20
  W_theta: 20
  W_u: 1
  W_pN: 20
  W_thetaN: 20
planner:
  backend: ipopt
  transcription: multiple_shooting
