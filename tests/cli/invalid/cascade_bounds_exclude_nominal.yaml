# expect: `controller.position.bounds.mass\[0\]`: expected a finite number in \(0, 1\]
vehicle:
  mass: 1.0
  inertia: [3.2e-3, 3.2e-3, 5.0e-3]
controller:
  type: experiment_cascade
  position:
    bounds: {mass: [1.2, 2.0]}
reference:
  type: hover
  position: [0, 0, 1]
simulation:
  duration: 2
  control_rate: 1000

