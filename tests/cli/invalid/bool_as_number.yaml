# expect: `vehicle.limit_motor_speeds`: expected `true` or `false`, got `1`
vehicle:
  mass: 1.0
  limit_motor_speeds: 1
  inertia: [3.2e-3, 3.2e-3, 5.0e-3]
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
