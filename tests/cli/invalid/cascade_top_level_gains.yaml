# expect: `controller.gains`: not allowed here: the experiment cascade is configured in its `position` and `attitude` blocks
vehicle:
  mass: 1.0
  inertia: [3.2e-3, 3.2e-3, 5.0e-3]
controller:
  type: experiment_cascade
  gains: {k1: [1, 1, 1]}
reference:
  type: hover
  position: [0, 0, 1]
simulation:
  duration: 2
  control_rate: 1000

