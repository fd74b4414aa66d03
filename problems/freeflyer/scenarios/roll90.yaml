# Large-rotation experiment (issue 18, docs/attitude.md): the standalone NMPC given a
# 90 degree roll of its attitude set point (about x, the position held), with the
# controller of Sec. 6.3.2 (N = 20, ts = 0.1 s, W_p = W_theta = 20, W_u = 1) and the
# motors' limit only.  controller.attitude_error chooses the attitude residual
# (dtheta, psi, e_R, log); scripts/attitude.sh flies it with each.  The offline
# problem below is only the schema's required part: this experiment does not plan.
# Schema: docs/scenarios.md.
name: roll90
description: Standalone NMPC, 90 degree roll set point (attitude errors, docs/attitude.md)
model:
  family: freeflyer
  configuration: single
horizon:
  knots: 201
  dt: 0.1
initial: {p: [0, 0, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
# q = [cos 45 deg, sin 45 deg, 0, 0]
goal: {p: [0, 0, 5], v: [0, 0, 0], q: [0.7071067811865476, 0.7071067811865476, 0, 0], w: [0, 0, 0]}
cost:
  type: nmpc
  weights: {p: 20, q: 20, u: 1}
controller:
  N: 20
  ts: 0.1
  W_p: 20
  W_theta: 20
  W_u: 1
  W_pN: 20
  W_thetaN: 20
  attitude_error: dtheta
  bounds: {u: {lower: -10000, upper: 10000, unit: rpm}}   # the motors' limit only
simulation:
  duration: 40
  reference: setpoint
  waypoints:
    - {t: 0, q: [0.7071067811865476, 0.7071067811865476, 0, 0]}
  delay: measured
