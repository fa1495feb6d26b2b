# expect: invalid configuration: field `controller.cascade.position_rate_hz`: expected a rate that divides settings.control_rate_hz
vehicle:
  mass: 1.0
  inertia: [3.2e-3, 3.2e-3, 5.0e-3]
controller:
  type: experiment_cascade
  position: {rate: 300}
reference:
  type: hover
  position: [0, 0, 1]
simulation:
  duration: 2
  control_rate: 1000

