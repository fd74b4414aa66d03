# Thesis Table 6.3 (Sec. 6.4): a single Space CoBot steps 5 m along y, with the
# state and control bounds of eqs. 6.2-6.7 (Table 6.1, row 2).  Schema: docs/scenarios.md.
name: step
description: Single Space CoBot, 5 m step along y, bounds 6.2-6.7 (Table 6.3)
model:
  family: freeflyer
  configuration: single
horizon:
  knots: 1001          # Table 6.2: N_TO
  dt: 0.1              # Table 6.2: t [s]
initial: {p: [0, 0, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
goal: {p: [0, 5, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
cost:
  type: lqr_tracking   # eqs. 5.36-5.39
  attitude: raw        # q - q_f on the 4 components, as the thesis's ALTRO cost
  weights: {p: 10, v: 10, q: 400, w: 400, u: 100}   # Q_p, Q_p, Q_Theta, Q_Theta, R
  terminal_factor: 10  # Sec. 6.3.1: Q_pN = 10 Q_p, Q_ThetaN = 10 Q_Theta
bounds:
  u: {lower: -4000, upper: 4000, unit: rpm}   # eq. 6.2
  v: [-0.4, 0.4]                              # eq. 6.3 [m/s]
  w: [-0.3, 0.3]                              # eq. 6.4 [rad/s]
  p: {lower: [-2, -1, 3], upper: [2, 15, 7]}  # eqs. 6.5-6.7 [m]
controller:            # Sec. 6.3.2
  N: 20
  ts: 0.1
  W_p: 20
  W_theta: 20
  W_u: 1
  W_pN: 20
  W_thetaN: 20
  bounds: {u: {lower: -10000, upper: 10000, unit: rpm}}   # Sec. 6.3.1: the plan's bounds dropped, the motors' limit kept
  obstacles: true      # the barriers stay hard constraints (the thesis's NMPC ignored obstacles)
planner:
  backend: ipopt
  transcription: multiple_shooting
simulation:            # Table 6.3 / Figs. 6.10-6.13: track the plan on the plant
  reference: plan
  delay: measured
