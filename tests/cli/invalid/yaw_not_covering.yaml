# expect: `reference.yaw\[1\].t`: expected a time >= the last waypoint
vehicle:
  mass: 1.0
  inertia: [3.2e-3, 3.2e-3, 5.0e-3]
controller:
  type: adaptive_backstepping
reference:
  type: waypoints
  waypoints:
    - {t: 0, position: [0, 0, 0]}
    - {t: 5, position: [0, 0, 1]}
  yaw:
    - {t: 0, yaw: 0}
    - {t: 3, yaw: 0.1}
events:
  - {action: attach, at_time: 2, mass: 0.2}
simulation:
  duration: 5
