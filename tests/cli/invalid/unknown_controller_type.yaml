# expect: `controller.type`: expected one of `adaptive_backstepping`, `adaptive_motor_speed`, `baseline` or `experiment_cascade`, got `pid`
vehicle:
  mass: 1.0
  inertia: [3.2e-3, 3.2e-3, 5.0e-3]
controller:
  type: pid
reference:
  type: waypoints
  waypoints:
    - {t: 0, position: [0, 0, 0]}
    - {t: 5, position: [0, 0, 1]}
events:
  - {action: attach, at_time: 2, mass: 0.2}
simulation:
  duration: 5
