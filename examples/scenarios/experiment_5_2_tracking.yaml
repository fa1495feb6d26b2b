# The paper's Section 5.2 experiment as a simulation: minimum-snap tracking with an uncertain mass
# (the controller is told 1.195 kg, the vehicle with its load platform weighs 1.271 kg).
#
# Reading of the printed lists (they have unequal lengths): 7 times t = [0, 10, 15, 25, 30, 40, 45] s
# and x, y as printed; z lacks an entry and is read as z = [0, 0.5, 0.5, 0.5, 0.5, 0.5, 0] m (hold
# 0.5 m, land at 45 s); the 6-entry velocity lists get a final 0 (at rest at the end):
# xdot = [0, 0, 0, -0.1, 0, 0, 0], ydot = [0, 0, -0.1, 0, -0.1, 0, 0] m/s; "ydot = zdot" is read
# as the y list only, zdot = 0 (z is held constant while ydot is non-zero).
name: experiment_5_2_tracking
description: Section 5.2, tracking with uncertain mass (simulated, true-state sensing)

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
  # True-state sensing until the real-sensors issue adds the experiment's 100 Hz motion capture with
  # 8.33 ms delay and the inner attitude loop (it will upgrade this file).
  velocity: true

simulation:
  control_rate: 500
  duration: 45
