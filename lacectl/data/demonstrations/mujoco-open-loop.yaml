name: mujoco-open-loop
backend: mujoco
description: >
  The thesis's 12-move human demonstration on the MuJoCo shoe: the same moves
  as pybullet-open-loop, which lift both laces on MuJoCo too (the scene and
  the gripper control are the same; only the contact model differs). Per move
  and arm: [dx, dy, dz, dw] in metres. Stage 1 is moves 0-3.
moves:
  - {name: tilt up and align,          stage: 1, left: [0.05, 0, 0, 0],      right: [-0.05, 0, 0, 0]}
  - {name: go towards the shoe,        stage: 1, left: [0, 0.075, -0.04, 0], right: [0, -0.075, -0.04, 0]}
  - {name: push into the lace,         stage: 1, left: [-0.17, 0, 0, 0],     right: [0.17, 0, 0, 0]}
  - {name: lift the lace,              stage: 1, left: [0, 0, 0.2, 0],       right: [0, 0, 0.2, 0]}
  - {name: lift, align, come together, stage: 2, left: [0.2, 0.1, 0, 0.1],   right: [-0.1, 0, 0.1, 0]}
  - {name: come together,              stage: 2, left: [0, 0.1, 0, 0],       right: [0, -0.1, 0, 0]}
  - {name: close left gripper,         stage: 2, left: [0, 0, 0, -0.1],      right: [0, 0, 0, 0]}
  - {name: align for 2nd lace 1,       stage: 2, left: [0, -0.1, 0.05, 0],   right: [-0.05, 0, -0.05, 0]}
  - {name: align for 2nd lace 2,       stage: 2, left: [0, 0, 0.05, 0],      right: [0, -0.15, -0.1, 0.1]}
  - {name: close right gripper,        stage: 2, left: [0, 0, 0, 0],         right: [0, 0, 0, -0.1]}
  - {name: final pull 1,               stage: 2, left: [0, -0.1, -0.05, 0],  right: [0, 0.1, 0.1, 0]}
  - {name: final pull 2,               stage: 2, left: [-0.1, -0.2, -0.1, 0], right: [0, 0.3, -0.05, 0]}
