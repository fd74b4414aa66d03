name: base
simulation: {sensor: {model: ideal, rate_hz: 0}}
model:
  family: freeflyer
  configuration: single
horizon: {knots: 11, dt: 0.1}
initial: {p: [0, 0, 5], q: [1, 0, 0, 0]}
goal: {p: [0, 5, 5], v: [0, 0, 0]}
cost:
  weights: {p: 10, v: 10, q: 400, w: 400, u: 100}
bounds:
  u: {lower: -4000, upper: 4000, unit: rpm}
  p: {lower: [-2, -1, 3], upper: [2, 15, 7]}
obstacles:
  - {center: [0, 2.5, 5], radius: 0.2}
