# Thesis Table 6.8, transport phase (Sec. 6.6.2): the formation with its 6 kg
# cuboid payload (12 inputs, r_clear 1 m) carries it from the pickup pose [0, 8, 5]
# back to [0, 0, 5] past the obstacle; position bounds 6.13-6.15 with 6.18
# (3 <= p_z <= 7) and 6.19 (-4 <= p_x <= 0: left deviation); v, w, u by 6.3, 6.4,
# 6.2; NMPC W_p = W_theta = 500, W_u = 0.1.  Schema: docs/scenarios.md.
name: formation_transport
description: Formation with payload transports it back to the start around one obstacle (Table 6.8)
model:
  family: freeflyer
  configuration: formation
  clearance_radius: 1.0   # r_clear, Sec. 6.6
horizon:
  knots: 1001
  dt: 0.1
initial: {p: [0, 8, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
goal: {p: [0, 0, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
cost:
  type: lqr_tracking
  attitude: raw
  weights: {p: 10, v: 10, q: 2000, w: 2000, u: 100}   # Table 6.8, terminal column
  terminal_factor: 10
bounds:
  u: {lower: -4000, upper: 4000, unit: rpm}   # eq. 6.2, all 12 rotors
  v: [-0.4, 0.4]                              # eq. 6.3
  w: [-0.3, 0.3]                              # eq. 6.4
  p: {lower: [-4, -1, 3], upper: [0, 15, 7]}  # eqs. 6.19, 6.14, 6.18
obstacles:
  - {center: [0, 5, 5], radius: 1, margin: 0.5}   # the approach phase's obstacle
controller:
  N: 20
  ts: 0.1
  W_p: 500             # Sec. 6.6.2
  W_theta: 500
  W_u: 0.1
  W_pN: 500
  W_thetaN: 500
  bounds: {u: {lower: -10000, upper: 10000, unit: rpm}}   # Sec. 6.3.1: the plan's bounds dropped, the motors' limit kept
  obstacles: true      # the NMPC keeps the barriers (the thesis's NMPC ignored obstacles),
  soft: {obstacles: {}}   # as exact-penalty soft rows (l1 1000, l2 100): a state measured inside is steered out
  obstacle_backoff: 0.004 # the NMPC's barrier 4 mm outside the true one: room for noise (docs/reliability.md)
planner:
  backend: ipopt
  transcription: multiple_shooting
simulation:            # Sec. 6.6.2: one NMPC per vehicle on the joint model, each applying its own 6 inputs
  reference: plan
  delay: measured
