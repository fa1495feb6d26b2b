# The paper's Section 5.3 circle experiment as a simulation: x = cos(0.2 t), y = sin(0.2 t), climb
# to 0.7 m and hold, all Euler references zero; an object (100 g, the paper's attached object) is
# attached at t = 25 s.
#
# Reading: the experiment stops on the circle at 25 s while the operator attaches the object and
# resumes at 45 s, landing at 70 s. The closed-form circle reference cannot pause, so here the
# object is attached at 25 s while the vehicle keeps flying the circle, and the run ends at 70 s
# without the landing. The vehicle starts at rest on the ground below the circle's start (1, 0).
name: experiment_circle_attach
description: Section 5.3 circle, 100 g attached at 25 s in flight (simulated, experiment configuration)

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
  initial_state:
    position: [1, 0, 0]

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
  type: circle
  center: [0, 0]
  radius: 1.0           # m
  angular_rate: 0.2     # rad/s
  phase: 0
  start_altitude: 0
  altitude: 0.7         # m
  climb_start: 0
  climb_duration: 5     # s
  yaw: 0

events:
  - {action: attach, at_time: 25, mass: 0.1, label: attach_100g}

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
  duration: 70
