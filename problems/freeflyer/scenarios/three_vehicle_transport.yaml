# Beyond the thesis (issue 17): three Space CoBots, rigidly holding a 9 kg cuboid,
# carry it from [0, 0, 5] to [0, 8, 5] past one obstacle.  The vehicles form an
# equilateral triangle of 0.8 m sides (the thesis formation's spacing) in the
# assembly's x-y plane; the 0.9 x 0.9 x 0.1 m cuboid hangs 0.2 m below the
# triangle's centroid (18 inputs, written out under model.assembly: docs/scenarios.md).
# Bounds and weights follow the formation transport (Table 6.8, Sec. 6.6.2).  The
# position bounds leave one way round the obstacle: the right deviation (p_x >= 0,
# as eq. 6.17) within 4 <= p_z <= 6.  With the formation's 3 <= p_z <= 7 the NLP
# has a second local optimum over the top of the barrier (p_z = 7, cost +3.8 %),
# where ALTRO settles; Ipopt started from it stays there (docs/experiments.md).
name: three_vehicle_transport
description: Three Space CoBots carry a 9 kg cuboid past one obstacle (18 inputs, model.assembly)
model:
  family: freeflyer
  assembly:
    vehicles:
      - {name: cobot1, position: [0, -0.4, 0]}
      - {name: cobot2, position: [0, 0.4, 0]}
      - {name: cobot3, position: [0.6928203230275509, 0, 0]}   # 0.8 m from both: 0.4 sqrt(3)
    payloads:
      - {name: cuboid, shape: cuboid, mass: 9, size: [0.9, 0.9, 0.1], position: [0.23094010767585033, 0, -0.2]}
  clearance_radius: 1.0   # r_clear: encloses the triangle (vehicles 0.46 m from the centroid, rotors 0.16 m further)
horizon:
  knots: 1001
  dt: 0.1
initial: {p: [0, 0, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
goal: {p: [0, 8, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
cost:
  type: lqr_tracking
  attitude: raw
  weights: {p: 10, v: 10, q: 2000, w: 2000, u: 100}   # the formation transport's (Table 6.8)
  terminal_factor: 10
bounds:
  u: {lower: -4000, upper: 4000, unit: rpm}   # eq. 6.2, all 18 rotors
  v: [-0.4, 0.4]                              # eq. 6.3
  w: [-0.3, 0.3]                              # eq. 6.4
  p: {lower: [0, -1, 4], upper: [4, 15, 6]}   # right deviation only (as eq. 6.17), 4 <= p_z <= 6
obstacles:
  - {center: [0, 4, 5], radius: 1, margin: 0.5}
controller:
  N: 20
  ts: 0.1
  W_p: 500             # the formation transport's (Sec. 6.6.2)
  W_theta: 500
  W_u: 0.1
  W_pN: 500
  W_thetaN: 500
  bounds: {u: {lower: -10000, upper: 10000, unit: rpm}}   # the plan's bounds dropped, the motors' limit kept
  obstacles: true
  soft: {obstacles: {}}   # exact-penalty soft rows (l1 1000, l2 100), as the formation transport
  obstacle_backoff: 0.004 # the NMPC's barrier 4 mm outside the true one (docs/reliability.md)
planner:
  backend: ipopt
  transcription: multiple_shooting
  # nx + nu = 31 is past the exact Hessian's 28 inputs (core::VectorFunction::kMaxHessianInputs):
  # Ipopt's limited-memory fallback stalls (Restoration_Failed); the Gauss-Newton Hessian converges.
  options: {hessian_approximation: gauss-newton}
simulation:            # one NMPC per vehicle on the joint 18-input model, each applying its own 6 inputs
  reference: plan
  delay: measured
