name: drake-open-loop
kind: open-loop
backend: drake
description: 'Stage 1 (moves 0-3) is the thesis''s human demonstration, unchanged. Stage 2 is a new first throw for drake:
  each lace hangs over its gripper''s fingers (a hook, not a grip), so the grippers lift both laces to 1.05 m, go to a circle
  of radius 0.17 m round the shoe top''s centre and turn round each other once (8 moves of 45 degrees, the hooks kept high
  so the laces hang down from them), which twists the two laces round each other once (braid sigma_1^2, a half knot); then
  they pull apart along y and down so the twist slides down to the shoe top. Per move and arm: [dx, dy, dz, dw] in metres.
  The same moves as mujoco-open-loop and pybullet-open-loop except the last: on Drake (SAP solver, lagged friction) pulling
  down by 0.20 m left the twist at |Lk| 0.749 from nominal, a hair under the 0.75 a throw needs (0.92 after the turn), so
  Drake pulls down by 0.15 m (|Lk| 0.83).'
moves:
- name: tilt up and align
  stage: 1
  left: [0.05, 0.0, 0.0, 0.0]
  right: [-0.05, 0.0, 0.0, 0.0]
- name: go towards the shoe
  stage: 1
  left: [0.0, 0.075, -0.04, 0.0]
  right: [0.0, -0.075, -0.04, 0.0]
- name: push into the lace
  stage: 1
  left: [-0.17, 0.0, 0.0, 0.0]
  right: [0.17, 0.0, 0.0, 0.0]
- name: lift the lace
  stage: 1
  left: [0.0, 0.0, 0.2, 0.0]
  right: [0.0, 0.0, 0.2, 0.0]
- name: lift both laces to 1.05 m
  stage: 2
  left: [1.3877787807814457e-17, -2.7755575615628914e-17, 0.39, 0.0]
  right: [-1.3877787807814457e-17, 2.7755575615628914e-17, 0.39, 0.0]
- name: to the circle round the shoe top
  stage: 2
  left: [0.12, 0.044999999999999984, 0.0, 0.0]
  right: [-0.12, -0.044999999999999984, 0.0, 0.0]
- name: turn round each other 1/8
  stage: 2
  left: [0.1202081528017131, 0.04979184719828693, 0.0, 0.0]
  right: [-0.1202081528017131, -0.04979184719828693, 0.0, 0.0]
- name: turn round each other 2/8
  stage: 2
  left: [0.049791847198286915, 0.12020815280171308, 0.0, 0.0]
  right: [-0.049791847198286915, -0.12020815280171308, 0.0, 0.0]
- name: turn round each other 3/8
  stage: 2
  left: [-0.049791847198286915, 0.12020815280171308, 0.0, 0.0]
  right: [0.049791847198286915, -0.12020815280171308, 0.0, 0.0]
- name: turn round each other 4/8
  stage: 2
  left: [-0.12020815280171308, 0.04979184719828693, 0.0, 0.0]
  right: [0.12020815280171308, -0.04979184719828693, 0.0, 0.0]
- name: turn round each other 5/8
  stage: 2
  left: [-0.1202081528017131, -0.049791847198286915, 0.0, 0.0]
  right: [0.1202081528017131, 0.049791847198286915, 0.0, 0.0]
- name: turn round each other 6/8
  stage: 2
  left: [-0.04979184719828693, -0.12020815280171307, 0.0, 0.0]
  right: [0.04979184719828693, 0.12020815280171307, 0.0, 0.0]
- name: turn round each other 7/8
  stage: 2
  left: [0.0497918471982869, -0.12020815280171311, 0.0, 0.0]
  right: [-0.0497918471982869, 0.12020815280171311, 0.0, 0.0]
- name: turn round each other 8/8
  stage: 2
  left: [0.12020815280171308, -0.04979184719828693, 0.0, 0.0]
  right: [-0.12020815280171308, 0.04979184719828693, 0.0, 0.0]
- name: pull apart, the twist down to the shoe
  stage: 2
  left: [2.7755575615628914e-17, -0.07999999999999999, -0.15, 0.0]
  right: [-2.7755575615628914e-17, 0.07999999999999999, -0.15, 0.0]
