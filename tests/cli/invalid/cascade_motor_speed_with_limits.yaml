# expect: `controller.position.limits`: not allowed here: the motor-speed form's output is bounded by the controller's `rotor.min_speed` and `rotor.max_speed`
vehicle:
  mass: 1.0
  inertia: [3.2e-3, 3.2e-3, 5.0e-3]
controller:
  type: experiment_cascade
  position:
    thrust_input: motor_speed
    limits: {max_thrust: 20}
reference:
  type: hover
  position: [0, 0, 1]
simulation:
  duration: 2
  control_rate: 1000

