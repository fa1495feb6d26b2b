# expect: `controller.position.gains.k2\[2\]`: expected a finite number in \(0, 10000\] \[1/s\], got `-5`
vehicle:
  mass: 1.0
  inertia: [3.2e-3, 3.2e-3, 5.0e-3]
controller:
  type: experiment_cascade
  position:
    gains: {k2: [6.1, 5.4, -5]}
reference:
  type: hover
  position: [0, 0, 1]
simulation:
  duration: 2
  control_rate: 1000

