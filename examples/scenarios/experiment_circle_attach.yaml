# The paper's Section 5.3 circle experiment as a simulation: x = cos(0.2 t), y = sin(0.2 t), climb
# to 0.7 m and hold, all Euler references zero; an object (100 g, the paper's attached object) is
# attached at t = 25 s.
#
# Reading: the experiment stops on the circle at 25 s while the operator attaches the object and
# resumes at 45 s, landing at 70 s. The closed-form circle reference cannot pause, so here the
# object is attached at 25 s while the vehicle keeps flying the circle, and the run ends at 70 s
# without the landing. The vehicle starts at rest on the ground below the circle's start (1, 0).
name: experiment_circle_attach
description: Section 5.3 circle, 100 g attached at 25 s in flight (simulated, true-state sensing)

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
  type: adaptive_backstepping
  # Section 5: k1 = diag(0.9, 1.6, 2.0), k2 = diag(6.1, 5.4, 5.0), mass adaptation rate 1.5, no
  # inertia adaptation (the flight controller closed the attitude loop; here the Section 4 attitude
  # gains are used). The printed mass bounds [0.8, 1.1] kg exclude the vehicle itself (1.195 kg), so
  # the bounds are kept relative: [0.5, 2] x the nominal 1.195 kg.
  preset: paper_experiment
  nominal:
    mass: 1.195                    # what the controller is told: the bare quadrotor
    inertia: [3.2e-3, 3.2e-3, 5.0e-3]
  bounds:
    mass: [0.5, 2.0]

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
  # True-state sensing until the real-sensors issue adds the experiment's 100 Hz motion capture with
  # 8.33 ms delay and the inner attitude loop (it will upgrade this file).
  velocity: true

simulation:
  control_rate: 500
  duration: 70
