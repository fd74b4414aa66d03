# Beyond the thesis (issue 17): the three vehicles of three_vehicle_transport,
# without the payload (an assembly of vehicles only: the approach case, each
# vehicle flies free and tracks the plan at its own offset), approach the pickup
# pose [0, 0, 5] from [0, -6, 5]; the 9 kg cuboid waits there, is grasped when all
# three arrive, and the transport (three_vehicle_transport) carries it past the
# obstacle.  Weights and bounds as the formation approach (Table 6.8, Sec. 6.6.1).
name: three_vehicle_payload
description: Three Space CoBots approach, grasp a 9 kg cuboid and carry it past one obstacle (model.assembly)
model:
  family: freeflyer
  assembly:
    vehicles:   # the transport's vehicles at the same relative mounts (checked at the grasp)
      - {name: cobot1, position: [0, -0.4, 0]}
      - {name: cobot2, position: [0, 0.4, 0]}
      - {name: cobot3, position: [0.6928203230275509, 0, 0]}
  clearance_radius: 1.0
horizon:
  knots: 1001
  dt: 0.1
initial: {p: [0, -6, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
goal: {p: [0, 0, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
cost:
  type: lqr_tracking
  attitude: raw
  weights: {p: 10, v: 10, q: 400, w: 400, u: 100}   # the formation approach's (Table 6.8)
  terminal_factor: 10
bounds:
  u: {lower: -4000, upper: 4000, unit: rpm}   # eq. 6.2, all 18 rotors
  v: [-0.4, 0.4]                              # eq. 6.3
  w: [-0.3, 0.3]                              # eq. 6.4
  p: {lower: [-2, -8, 4], upper: [2, 1, 6]}
controller:            # each vehicle runs the single-vehicle NMPC (Sec. 6.6.1)
  N: 20
  ts: 0.1
  W_p: 20
  W_theta: 20
  W_u: 1
  W_pN: 20
  W_thetaN: 20
  bounds: {u: {lower: -10000, upper: 10000, unit: rpm}}   # the plan's bounds dropped, the motors' limit kept
  obstacles: true
planner:
  backend: ipopt
  transcription: multiple_shooting
  options: {hessian_approximation: gauss-newton}   # nx + nu = 31: no exact Hessian (docs/scenarios.md)
simulation:
  reference: plan
  delay: measured
  then: three_vehicle_transport   # entered at the grasp
  grasp: {tolerance_p: 0.05, tolerance_v: 0.05, timeout: 30}
