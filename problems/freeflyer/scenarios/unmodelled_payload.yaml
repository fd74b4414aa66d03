# Thesis Fig. 6.14 (Sec. 6.4.1): the single-vehicle NMPC flies a Space CoBot
# that carries the 6 kg payload of Sec. 5.2 without knowing it.  The controller
# and the plan use the single-vehicle model (the step of Table 6.3) and the
# payload run's NMPC weights (W_p = W_theta = 50, Sec. 6.4.1), so that
# step_payload.yaml (the same step with the payload modelled) is the direct
# comparison.  The controller measures the vehicle's own CoM.  Schema: docs/scenarios.md.
name: unmodelled_payload
description: Step with an unmodelled 6 kg payload on the plant (Fig. 6.14)
model:
  family: freeflyer
  configuration: single
horizon:
  knots: 1001
  dt: 0.1
initial: {p: [0, 0, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
goal: {p: [0, 5, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
cost:
  type: lqr_tracking
  attitude: raw
  weights: {p: 10, v: 10, q: 400, w: 400, u: 100}   # Table 6.3
  terminal_factor: 10
bounds:
  u: {lower: -4000, upper: 4000, unit: rpm}   # eq. 6.2
  v: [-0.4, 0.4]                              # eq. 6.3
  w: [-0.3, 0.3]                              # eq. 6.4
  p: {lower: [-2, -1, 3], upper: [2, 15, 7]}  # eqs. 6.5-6.7
controller:
  N: 20
  ts: 0.1
  W_p: 50              # as step_payload (Sec. 6.4.1)
  W_theta: 50
  W_u: 1
  W_pN: 50
  W_thetaN: 50
  bounds: {u: {lower: -10000, upper: 10000, unit: rpm}}   # the motors' limit
simulation:
  reference: plan
  delay: measured
  plant: {configuration: payload}   # the plant carries what the controller does not model
planner:
  backend: ipopt
  transcription: multiple_shooting
