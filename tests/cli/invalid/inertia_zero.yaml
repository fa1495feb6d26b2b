# expect: `vehicle.inertia\[2\]`: expected a finite number in \(0, 1000\] \[kg m\^2\], got `0`
vehicle:
  mass: 1.0
  inertia: [3.2e-3, 3.2e-3, 0]
controller:
  type: adaptive_backstepping
reference:
  type: waypoints
  waypoints:
    - {t: 0, position: [0, 0, 0]}
    - {t: 5, position: [0, 0, 1]}
events:
  - {action: attach, at_time: 2, mass: 0.2}
simulation:
  duration: 5
