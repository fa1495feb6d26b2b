# expect: `controller.position`: not allowed here: `position` and `attitude` configure `type: experiment_cascade` only
vehicle:
  mass: 1.0
  inertia: [3.2e-3, 3.2e-3, 5.0e-3]
controller:
  type: adaptive_backstepping
  position: {preset: robust}

reference:
  type: hover
  position: [0, 0, 1]
simulation:
  duration: 2
  control_rate: 1000

