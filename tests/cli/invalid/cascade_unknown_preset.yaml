# expect: `controller.position.preset`: expected one of `robust` or `paper_experiment`, got `paper_simulation`
vehicle:
  mass: 1.0
  inertia: [3.2e-3, 3.2e-3, 5.0e-3]
controller:
  type: experiment_cascade
  position: {preset: paper_simulation}
reference:
  type: hover
  position: [0, 0, 1]
simulation:
  duration: 2
  control_rate: 1000

