# Thesis Table 6.6 (Sec. 6.5.2): obstacle.yaml with the payload modelled and the
# attitude weight raised to 800.  Schema: docs/scenarios.md.
name: obstacle_payload
description: Single Space CoBot with payload, 10 m along y around one obstacle (Table 6.6)
model:
  family: freeflyer
  configuration: payload
  clearance_radius: 0.5   # r_clear: Sec. 6.5.2 keeps the single-vehicle value
horizon:
  knots: 1001
  dt: 0.1
initial: {p: [0, 0, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
goal: {p: [0, 10, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
cost:
  type: lqr_tracking
  attitude: raw
  weights: {p: 10, v: 10, q: 800, w: 800, u: 100}   # Table 6.6
  terminal_factor: 10
bounds:
  u: {lower: -4000, upper: 4000, unit: rpm}   # eq. 6.2
  v: [-0.4, 0.4]                              # eq. 6.3
  w: [-0.3, 0.3]                              # eq. 6.4
  p: {lower: [-2, -1, 3], upper: [2, 15, 7]}  # eqs. 6.5-6.7
obstacles:
  - {center: [0, 5, 5], radius: 1, margin: 0.5}   # Table 6.6
controller:            # Sec. 6.5.2 keeps the NMPC weights of Sec. 6.3.2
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
simulation:            # Table 6.6
  reference: plan
  delay: measured
