# The paper's Section 4 simulation flown by the motor-speed-input adaptive controller of
# Section 3.3: it commands the four motor speeds and estimates m/kF, Ix/(d kF), Iy/(d kF), Iz/kM
# (docs/theory.md, "Motor-speed input"). Its nominal rotor is 30 % off the true one in kF, kM and
# d, and its estimates start at 0.8 kg and half the inertia; a 0.2 kg object, unknown to it, is
# picked up at t = 10 s at (0, 1, 1) m. Default (robust) preset. Sensing: true state.
name: paper_pickup_motor_speed
description: Section 4 pick-up, motor-speed adaptive controller, rotor coefficients 30 % off

vehicle:
  model: rigid_body
  mass: 1.0                       # kg
  inertia: [3.2e-3, 3.2e-3, 5.0e-3]   # kg m^2
  gravity: 9.8
  rotor:
    thrust_coefficient: 1.23e-7   # kF, N/rpm^2
    moment_coefficient: 1.5e-8    # kM, N m/rpm^2
    arm_length: 0.5               # d, m (as printed)
    min_speed: 0
    max_speed: 7057               # rpm: 2.5 x the 1 kg hover thrust per motor
  limit_motor_speeds: true
  initial_state:
    position: [0, 0, 0]

controller:
  type: adaptive_motor_speed
  preset: robust
  rotor:                          # what the controller believes: kF, kM and d all 1.3 x true
    thrust_coefficient: 1.599e-7
    moment_coefficient: 1.95e-8
    arm_length: 0.65
    min_speed: 0
    max_speed: 7057
  initial_estimates:
    mass: 0.8
    inertia: [1.6e-3, 1.6e-3, 2.5e-3]

reference:
  type: waypoints
  # Position and velocity fixed at every waypoint; acceleration and jerk zero at both ends.
  waypoints:
    - {t: 0,  position: [0, 0, 0],  velocity: [0, 0, 0],       acceleration: [0, 0, 0], jerk: [0, 0, 0]}
    - {t: 5,  position: [0, 0, 1],  velocity: [0, 0, 0]}
    - {t: 10, position: [0, 1, 1],  velocity: [0, 0.1, 0]}
    - {t: 15, position: [0, 2, 1],  velocity: [-0.1, 0.1, 0]}
    - {t: 25, position: [-2, 2, 1], velocity: [-0.1, -0.1, 0]}
    - {t: 35, position: [-2, 0, 1], velocity: [0, 0, 0],       acceleration: [0, 0, 0], jerk: [0, 0, 0]}
  # Yaw waypoints every 5 s, zero yaw rate and acceleration at each.
  yaw:
    - {t: 0,  yaw: 0}
    - {t: 5,  yaw: 0}
    - {t: 10, yaw: 0.3490658503988659}   # pi/9
    - {t: 15, yaw: 0}
    - {t: 20, yaw: 0.3490658503988659}
    - {t: 25, yaw: 0}
    - {t: 30, yaw: 0.3490658503988659}
    - {t: 35, yaw: 0}
  yaw_rest_at_waypoints: true

events:
  - {action: attach, at_time: 10, mass: 0.2, label: pickup}

sensors:
  velocity: true   # true-state sensing (no motion capture / IMU models)

simulation:
  mode: sampled
  control_rate: 500    # Hz, zero-order hold
  duration: 35         # s
  seed: 1
