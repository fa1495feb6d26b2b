# expect: `controller.attitude.rate_pid`: unknown key `rate_pid`
vehicle:
  mass: 1.0
  inertia: [3.2e-3, 3.2e-3, 5.0e-3]
controller:
  type: experiment_cascade
  attitude: {rate_pid: [1, 1, 1]}
reference:
  type: hover
  position: [0, 0, 1]
simulation:
  duration: 2
  control_rate: 1000

