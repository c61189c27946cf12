shoe:
  radius: 0.09
  length: 0.5
  center:
  - 0.0
  - 0.0
  - 0.5
  friction: 0.3
lace:
  link_lengths:
  - 0.05
  - 0.05
  - 0.05
  - 0.05
  - 0.05
  - 0.05
  - 0.05
  - 0.05
  - 0.05
  - 0.05
  - 0.05
  - 0.05
  - 0.1
  - 0.1
  - 0.1
  - 0.1
  - 0.1
  - 0.1
  - 0.1
  radius: 0.01
  link_mass: 0.02
  joint_damping: 0.001
  joint_limit: 1.0
  friction: 0.5
  anchor_y: 0.06
  anchor_z: 0.6
connector:
  radius: 0.01
  friction: 0.0
gripper:
  body_size:
  - 0.146
  - 0.0725
  - 0.0495
  body_mass: 1.0
  finger_size:
  - 0.016
  - 0.075
  - 0.02
  finger_mass: 0.05
  block_size:
  - 0.016
  - 0.02
  - 0.02
  block_inset: 0.008
  max_width: 0.11
  friction: 1.0
  left_position:
  - 0.0
  - -0.29
  - 0.5
  left_rpy:
  - 0.14
  - 0.0
  - 0.0
  right_position:
  - 0.0
  - 0.29
  - 0.5
  right_rpy:
  - 3.0
  - 0.0
  - 0.0
  start_width: 0.01
controller:
  max_speed: 0.06
  update_period: 0.005
  max_width_step: 0.001
  kp: 10000.0
  ki: 1.0
  kd: 200.0
  kp_rot: 100.0
  ki_rot: 0.1
  kd_rot: 1.0
  force_limit: 10000.0
  torque_limit: 100.0
  gravity_compensation: true
  finger_force_limit: 40.0
  settle_speed: 0.02
  move_time_limit: 8.0
sim:
  gravity: -9.81
  settle_time: 0.5
  max_speed: 20.0
  max_link_gap: 0.01
  max_joint_excess: 0.5
backend:
  pybullet:
    numNonContactInnerIterations: 3
    timestep: 0.001
    numSolverIterations: 20
