# expect: `reference.waypoints\[1\].position`: missing required key
vehicle:
  mass: 1.0
  inertia: [3.2e-3, 3.2e-3, 5.0e-3]
controller:
  type: adaptive_backstepping
reference:
  type: waypoints
  waypoints:
    - {t: 0, position: [0, 0, 0]}
    - {t: 5}
events:
  - {action: attach, at_time: 2, mass: 0.2}
simulation:
  duration: 5
