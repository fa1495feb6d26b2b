# The paper's Section 5.2 experiment as a simulation: minimum-snap tracking with an uncertain mass
# (the controller is told 1.195 kg, the vehicle with its load platform weighs 1.271 kg).
#
# Reading of the printed lists (they have unequal lengths): 7 times t = [0, 10, 15, 25, 30, 40, 45] s
# and x, y as printed; z lacks an entry and is read as z = [0, 0.5, 0.5, 0.5, 0.5, 0.5, 0] m (hold
# 0.5 m, land at 45 s); the 6-entry velocity lists get a final 0 (at rest at the end):
# xdot = [0, 0, 0, -0.1, 0, 0, 0], ydot = [0, 0, -0.1, 0, -0.1, 0, 0] m/s; "ydot = zdot" is read
# as the y list only, zdot = 0 (z is held constant while ydot is non-zero).
name: experiment_5_2_tracking
description: Section 5.2, tracking with uncertain mass (simulated, experiment configuration)

vehicle:
  model: rigid_body
  # Quadrotor 1.195 kg + load platform 76 g. The paper gives no inertia, moment coefficient or arm
  # length for its experimental vehicle: the Section 4 values are used.
  mass: 1.271
  inertia: [3.2e-3, 3.2e-3, 5.0e-3]
  gravity: 9.8
  rotor:
    thrust_coefficient: 1.28e-7    # kF measured in the experiment, N/rpm^2
    moment_coefficient: 1.5e-8
    arm_length: 0.5
    min_speed: 0
    max_speed: 8000                # rpm: thrust-to-weight about 2.6 with the platform
  limit_motor_speeds: true

controller:
  # Section 5 experiment configuration (docs/theory.md, "Section 5 experiment configuration"): the
  # adaptive position loop (Steps 1-2 with the mass law) at the motion-capture rate sends thrust
  # and attitude set-points (eqs (61)-(62) with their rates as feed-forward) to a PX4-style
  # attitude/rate loop at the IMU rate, whose wrench goes to the onboard allocator.
  type: experiment_cascade
  nominal:
    mass: 1.195                    # what the controller is told: the bare quadrotor
    inertia: [3.2e-3, 3.2e-3, 5.0e-3]
  position:
    # Section 5: k1 = diag(0.9, 1.6, 2.0), k2 = diag(6.1, 5.4, 5.0), mass adaptation rate 1.5,
    # projection bounds [2/3, 4/3] x 1.195 kg = [0.797, 1.593] kg (the printed [0.8, 1.1] kg
    # exclude the vehicle itself; docs/theory.md explains the choice).
    preset: paper_experiment
    # The one change from the paper: mass adaptation rate 0.6 instead of 1.5. With the estimated
    # velocity, 1.5 limit-cycles (5.4 cm, the estimate pinned at both bounds; docs/theory.md).
    adaptation: {mass: {rate: 0.6}}
    rate: 100                      # Hz: positions reach the controller at 100 Hz
  # attitude: PX4-style defaults of AttitudeControllerParams (nominal inertia from `nominal`).

reference:
  type: waypoints
  waypoints:
    - {t: 0,  position: [0, 0, 0],      velocity: [0, 0, 0], acceleration: [0, 0, 0], jerk: [0, 0, 0]}
    - {t: 10, position: [0.5, 0, 0.5],  velocity: [0, 0, 0]}
    - {t: 15, position: [0.5, 0, 0.5],  velocity: [0, -0.1, 0]}
    - {t: 25, position: [0.5, -1, 0.5], velocity: [-0.1, 0, 0]}
    - {t: 30, position: [0, -1, 0.5],   velocity: [0, -0.1, 0]}
    - {t: 40, position: [0, 0, 0.5],    velocity: [0, 0, 0]}
    - {t: 45, position: [0, 0, 0],      velocity: [0, 0, 0], acceleration: [0, 0, 0], jerk: [0, 0, 0]}
  # Yaw zero throughout (no yaw list).

sensors:
  # Section 5 sensing: motion capture (OptiTrack) positions at 100 Hz with 8.33 ms delay and ~1 mm
  # noise; IMU attitude and gyro at 1 kHz (1 ms, 0.1 deg, 0.005 rad/s). Position and velocity
  # come from the delay-compensating motion-capture estimator (docs/estimation.md).
  velocity: estimator
  motion_capture: {enabled: true, rate: 100, delay: 8.33e-3, position_noise: 1.0e-3}
  imu: {enabled: true, rate: 1000, delay: 1.0e-3, attitude_noise: 1.745e-3, body_rate_noise: 0.005}

simulation:
  control_rate: 1000               # Hz: the inner loop runs at the IMU rate
  # Sensor noise changes the command at every tick: restarting CVODE there is measured 40 %
  # cheaper than letting its error test find the jumps, at 1.3e-7 m from a 1e-10 run (5.3).
  solver: {reinit_each_tick: true}
  duration: 45
