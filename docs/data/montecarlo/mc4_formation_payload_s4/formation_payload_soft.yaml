# Thesis Sec. 6.6 / Table 6.8 as one experiment: the approach of formation_approach.yaml
# (two free vehicles, each with the single-vehicle NMPC tracking the pair plan at its
# own offset), the grasp of the payload waiting at the pickup pose (all three bodies
# joined, momentum kept), then formation_transport.yaml (one NMPC per vehicle on the
# joint 12-input model, each applying its own 6 inputs) from where the grasp left the
# formation.  The approach problem: two Space CoBots without payload,
# planned as one virtual rigid body (configuration pair, r_clear 1 m), fly from
# [0, 0, 5] to the pickup pose [0, 8, 5] past the obstacle of Fig. 6.20.  Position
# bounds 6.13-6.15 narrowed by 6.16 (p_z >= 4: approach from above) and 6.17
# (p_x >= 0: right deviation); v, w, u bounded by 6.3, 6.4, 6.2.  Schema: docs/scenarios.md.
name: formation_payload
description: "Formation with payload (Table 6.8): approach, grasp, transport around one obstacle"
model:
  family: freeflyer
  configuration: pair
  clearance_radius: 1.0   # r_clear, Sec. 6.6
horizon:
  knots: 1001
  dt: 0.1
initial: {p: [0, 0, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
goal: {p: [0, 8, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
cost:
  type: lqr_tracking
  attitude: raw
  weights: {p: 10, v: 10, q: 400, w: 400, u: 100}   # Table 6.8, pickup column
  terminal_factor: 10
bounds:
  u: {lower: -4000, upper: 4000, unit: rpm}   # eq. 6.2, all 12 rotors
  v: [-0.4, 0.4]                              # eq. 6.3
  w: [-0.3, 0.3]                              # eq. 6.4
  p: {lower: [0, -1, 4], upper: [4, 15, 7]}   # eqs. 6.17, 6.14, 6.16
obstacles:
  - {center: [0, 5, 5], radius: 1, margin: 0.5}   # "similar to Fig. 6.20": our choice of (0, 5, 5)
controller:            # Sec. 6.6.1: each vehicle runs the single-vehicle NMPC of Sec. 6.3.2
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
simulation:
  reference: plan
  delay: measured
  then: formation_transport   # the transport phase (Sec. 6.6.2), entered at the grasp
  grasp: {tolerance_p: 0.05, tolerance_v: 0.05, timeout: 30}
