# expect: `controller.limits`: not allowed here: the motor-speed controller's output is bounded by `rotor.min_speed` and `rotor.max_speed`
vehicle:
  mass: 1.0
  inertia: [3.2e-3, 3.2e-3, 5.0e-3]
controller:
  type: adaptive_motor_speed
  limits: {min_thrust: 0, max_thrust: 20}
reference:
  type: waypoints
  waypoints:
    - {t: 0, position: [0, 0, 0]}
    - {t: 5, position: [0, 0, 1]}
events:
  - {action: attach, at_time: 2, mass: 0.2}
simulation:
  duration: 5
