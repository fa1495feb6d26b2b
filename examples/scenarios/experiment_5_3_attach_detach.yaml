# The paper's Section 5.3 experiment as a simulation: a 50 g object is attached at about 20 s and
# detached at about 65 s while the vehicle hovers for 20 s at (0.5, 0, 0.7) m and (0, -1, 0.7) m.
#
# Reading of the printed lists (9 times, 8 positions and velocities): the text's two 20 s hovers
# fix the reading. Waypoints at t = [0, 10, 15, 35, 45, 50, 70, 80, 85] s:
# x = [0, 0, 0.5, 0.5, 0.5, 0, 0, 0, 0], y = [0, 0, 0, 0, -1, -1, -1, 0, 0],
# z = [0, 0.7, 0.7, 0.7, 0.7, 0.7, 0.7, 0, 0] m, i.e. the hover point (0.5, 0, 0.7) is listed once
# where the text needs it twice (15 s and 35 s); xdot = [0, 0, 0, 0, -0.1, 0, 0, 0, 0] m/s (one 0
# inserted), all other velocities 0.
name: experiment_5_3_attach_detach
description: Section 5.3, attach 50 g at 20 s and detach it at 65 s (simulated, true-state sensing)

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
    - {t: 0,  position: [0, 0, 0],       velocity: [0, 0, 0], acceleration: [0, 0, 0], jerk: [0, 0, 0]}
    - {t: 10, position: [0, 0, 0.7],     velocity: [0, 0, 0]}
    - {t: 15, position: [0.5, 0, 0.7],   velocity: [0, 0, 0]}
    - {t: 35, position: [0.5, 0, 0.7],   velocity: [0, 0, 0]}
    - {t: 45, position: [0.5, -1, 0.7],  velocity: [-0.1, 0, 0]}
    - {t: 50, position: [0, -1, 0.7],    velocity: [0, 0, 0]}
    - {t: 70, position: [0, -1, 0.7],    velocity: [0, 0, 0]}
    - {t: 80, position: [0, 0, 0],       velocity: [0, 0, 0]}
    - {t: 85, position: [0, 0, 0],       velocity: [0, 0, 0], acceleration: [0, 0, 0], jerk: [0, 0, 0]}

events:
  - {action: attach, at_time: 20, mass: 0.05, label: attach_50g}
  - {action: detach, at_time: 65, label: detach_50g}

sensors:
  # True-state sensing until the real-sensors issue adds the experiment's 100 Hz motion capture with
  # 8.33 ms delay and the inner attitude loop (it will upgrade this file).
  velocity: true

simulation:
  control_rate: 500
  duration: 85
