# The paper's Section 4 simulation: a 1 kg quadrotor flies the minimum-snap waypoint trajectory
# and picks up a 0.2 kg object, unknown to the controller, at t = 10 s at (0, 1, 1) m.
# Controller: the library's default (robust) adaptive backstepping preset — vector thrust law,
# command-filtered attitude references, mass adaptation with leakage, projection bounds
# (docs/theory.md). The estimates start off the truth (0.8 kg, half the inertia) as in the
# simulator's Section 4 scenario. Sensing: true state (no sensor models).
name: paper_pickup_adaptive
description: Section 4 pick-up, default robust adaptive controller, full rigid-body plant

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
  type: adaptive_backstepping
  preset: robust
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
