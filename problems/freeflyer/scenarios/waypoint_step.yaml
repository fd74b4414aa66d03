# Thesis Fig. 6.4 (Sec. 6.2.2): the standalone NMPC given a 1 m step of its
# position set point along y (no offline plan), N = 20, ts = 0.1 s and the
# weights of Sec. 6.2.2: W_p = 1, W_theta = 10, W_u = 20, W_pN = 1000 W_p,
# W_thetaN = 1000 W_theta; no bounds (they come in Sec. 6.2.3), the motors' limit
# aside.  The offline problem below is only the schema's required part: this
# experiment does not plan.  Schema: docs/scenarios.md.
name: waypoint_step
description: Standalone NMPC, 1 m set-point step along y (Fig. 6.4)
model:
  family: freeflyer
  configuration: single
horizon:
  knots: 201
  dt: 0.1
initial: {p: [0, 0, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
goal: {p: [0, 1, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
cost:
  type: nmpc
  weights: {p: 1, q: 10, u: 20}
controller:
  N: 20
  ts: 0.1
  W_p: 1
  W_theta: 10
  W_u: 20
  W_pN: 1000
  W_thetaN: 10000
  bounds: {u: {lower: -10000, upper: 10000, unit: rpm}}   # the motors' limit only
simulation:
  duration: 20
  reference: setpoint
  waypoints:
    - {t: 0, p: [0, 1, 5]}
  delay: measured
