# Thesis Table 6.4 (Sec. 6.4.1): the step of Table 6.3 with the 6 kg spherical
# payload modelled (eq. 4.22); p is the composite CoM.  Bounds 6.2-6.7 as step.yaml.
# NMPC weights W_p = W_theta = 50 (Sec. 6.4.1).  Schema: docs/scenarios.md.
name: step_payload
description: Single Space CoBot with payload, 5 m step along y, bounds 6.2-6.7 (Table 6.4)
model:
  family: freeflyer
  configuration: payload
horizon:
  knots: 1001
  dt: 0.1
initial: {p: [0, 0, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
goal: {p: [0, 5, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
cost:
  type: lqr_tracking
  attitude: raw
  weights: {p: 10, v: 10, q: 400, w: 400, u: 100}   # Table 6.4
  terminal_factor: 10
bounds:
  u: {lower: -4000, upper: 4000, unit: rpm}   # eq. 6.2
  v: [-0.4, 0.4]                              # eq. 6.3
  w: [-0.3, 0.3]                              # eq. 6.4
  p: {lower: [-2, -1, 3], upper: [2, 15, 7]}  # eqs. 6.5-6.7
controller:
  N: 20
  ts: 0.1
  W_p: 50              # Sec. 6.4.1
  W_theta: 50
  W_u: 1
  W_pN: 50
  W_thetaN: 50
  bounds: {u: {lower: -10000, upper: 10000, unit: rpm}}   # Sec. 6.3.1: the plan's bounds dropped, the motors' limit kept
  obstacles: true      # the barriers stay hard constraints (the thesis's NMPC ignored obstacles)
planner:
  backend: ipopt
  transcription: multiple_shooting
simulation:            # Table 6.4 / Figs. 6.16-6.18
  reference: plan
  delay: measured
