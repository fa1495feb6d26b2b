# expect: :1[0-9]:[0-9]+: `sensors.velocity`: expected `motion_capture: \{enabled: true\}` with `velocity: estimator`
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
sensors:
  velocity: estimator
simulation:
  duration: 5
