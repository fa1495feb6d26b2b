# expect: `reference.waypoints`: expected a list of at least 2 waypoints
vehicle:
  mass: 1.0
  inertia: [3.2e-3, 3.2e-3, 5.0e-3]
controller:
  type: adaptive_backstepping
reference:
  type: waypoints
  waypoints:
    - {t: 0, position: [0, 0, 0]}
events:
  - {action: attach, at_time: 2, mass: 0.2}
simulation:
  duration: 5
