# expect: invalid configuration: field `settings.mode`: expected `sampled` for the experiment cascade
vehicle:
  mass: 1.0
  inertia: [3.2e-3, 3.2e-3, 5.0e-3]
controller:
  type: experiment_cascade

reference:
  type: hover
  position: [0, 0, 1]
simulation:
  duration: 2
  control_rate: 1000
  mode: continuous
