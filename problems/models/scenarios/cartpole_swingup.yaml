# Cart-pole swing-up (family cartpole, problems/models/cartpole.cpp).
# Reference: M. Kelly, "An Introduction to Trajectory Optimization: How to Do Your Own
# Direct Collocation", SIAM Review 59(4):849-904, 2017, Sec. 6: move the cart d = 1 m and
# bring the pole from hanging down (theta = 0) to upright (theta = pi) at rest in T = 2 s,
# |u| <= 20 N, |p| <= 2 m, minimizing the integral of u^2; guess: the straight line from
# the start to the goal, zero force.  Here the integral is the sum of u_k^2 over the 50
# intervals of dt = 0.04 s (an input-only tracking cost), the goal a terminal equality.
name: cartpole_swingup
description: "Cart-pole swing-up (Kelly 2017): p 0 -> 1 m, theta 0 -> pi in 2 s, |u| <= 20 N"
model:
  family: cartpole
  cart_mass: 1.0
  pole_mass: 0.3
  length: 0.5
  gravity: 9.81
horizon:
  knots: 51
  dt: 0.04
initial:
  p: [0]
  theta: [0]
goal:
  p: [1]
  theta: [3.141592653589793]
  v: [0]
  omega: [0]
cost:
  type: lqr_tracking
  weights: {u: 1}
bounds:
  p: [-2, 2]
  u: [-20, 20]
planner:
  backend: ipopt
  transcription: multiple_shooting
