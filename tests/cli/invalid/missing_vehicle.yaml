# expect: `vehicle`: missing required key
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
