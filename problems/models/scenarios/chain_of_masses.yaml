# The hanging chain of masses (family chain, problems/models/chain.cpp), the NMPC benchmark of
# ACADO and acados.  Reference: L. Wirsching, H. G. Bock, M. Diehl, "Fast NMPC of a chain of
# mass points connected by springs", Proc. IEEE CCA 2006 (model and parameters).
# Here: 3 free masses released from a straight horizontal line between the fixed end at the
# origin and the moved end at (1, 0, 0); in 3 s, with the end's speed within +-1 m/s per axis,
# bring the masses to rest while keeping the end near (1, 0, 0).  No terminal equality (so
# every backend, rti too, takes it); `masses` sets the chain's length (nx = 6 masses + 3).
name: chain_of_masses
description: "Chain of 3 masses on springs: damp the fall from a horizontal line in 3 s"
model:
  family: chain
  masses: 3
horizon:
  knots: 61
  dt: 0.05
initial:
  positions: [0.25, 0, 0, 0.5, 0, 0, 0.75, 0, 0]
  end: [1, 0, 0]
cost:
  type: lqr_tracking
  weights: {positions: 0, end: 10, velocities: 1, u: 0.1}
  reference: {end: [1, 0, 0]}
bounds:
  u: [-1, 1]
planner:
  backend: ipopt
  transcription: multiple_shooting
