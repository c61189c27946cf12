name: pybullet-closed-loop
kind: closed-loop
backend: pybullet
description: 'The open-loop demonstration (pybullet-open-loop) re-expressed relative to the laces: stage 1 (moves 0-3) is
  pybullet-closed-loop''s, unchanged; stage 2 is re-expressed from the nominal condition with each arm tracking its own lace
  at p = 0.05 m (the end of the lace''s first link, welded to the shoe, so the twist is placed relative to where the anchors
  are; ClosedLoopPolicy.from_open_loop''s rule, the nearest lace point, tracks the point of the lace that happens to hang
  over the fingers, and that point slides as the lace slides over them): per move and arm, the gripper goes to the point p
  metres along `lace` (from its anchor, as seen when the move starts) plus `offset` (world frame, m), and changes its width
  by dw. From the nominal condition it commands the same targets as the open-loop demonstration.'
moves:
- name: tilt up and align
  stage: 1
  left:
    lace: left
    p: 0.16
    offset: [0.05, -0.15298488080374947, 0.002073535919189462]
    dw: 0.0
  right:
    lace: right
    p: 0.16
    offset: [-0.05, 0.15298488080374947, 0.002073535919189462]
    dw: 0.0
- name: go towards the shoe
  stage: 1
  left:
    lace: left
    p: 0.16
    offset: [0.05, -0.07798488081533869, -0.03792646408081052]
    dw: 0.0
  right:
    lace: right
    p: 0.16
    offset: [-0.05, 0.07798488081533869, -0.03792646408081052]
    dw: 0.0
- name: push into the lace
  stage: 1
  left:
    lace: left
    p: 0.2
    offset: [-0.12000000000000001, -0.07798488080501553, 0.002073547840118428]
    dw: 0.0
  right:
    lace: right
    p: 0.2
    offset: [0.12000000000000001, 0.07798488080501553, 0.002073547840118428]
    dw: 0.0
- name: lift the lace
  stage: 1
  left:
    lace: left
    p: 0.27
    offset: [0.03585953748515468, -0.07978340109480919, 0.19988365857367574]
    dw: 0.0
  right:
    lace: right
    p: 0.27
    offset: [-0.03590100467775388, 0.07971438791519259, 0.19981221626206902]
    dw: 0.0
- name: lift both laces to 1.05 m
  stage: 2
  left:
    lace: left
    p: 0.05
    offset: [-0.12, -0.10500000059604644, 0.4500000357627869]
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset: [0.11999999813735485, 0.10500000059604644, 0.44999997615814213]
    dw: 0.0
- name: to the circle round the shoe top
  stage: 2
  left:
    lace: left
    p: 0.05
    offset: [-9.313225746154785e-10, -0.05999999314546586, 0.44999997615814213]
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset: [0.0, 0.06000000059604646, 0.44999997615814213]
    dw: 0.0
- name: turn round each other 1/8
  stage: 2
  left:
    lace: left
    p: 0.05
    offset: [0.1202081528017131, -0.010208153397759531, 0.44999997615814213]
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset: [-0.12020815268529778, 0.010208153397759531, 0.44999997615814213]
    dw: 0.0
- name: turn round each other 2/8
  stage: 2
  left:
    lace: left
    p: 0.05
    offset: [0.17, 0.10999999940395355, 0.4500000357627869]
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset: [-0.17, -0.10999999940395355, 0.44999997615814213]
    dw: 0.0
- name: turn round each other 3/8
  stage: 2
  left:
    lace: left
    p: 0.05
    offset: [0.12020815466435825, 0.23020815220566665, 0.44999997615814213]
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset: [-0.12020815373303567, -0.23020815220566665, 0.44999997615814213]
    dw: 0.0
- name: turn round each other 4/8
  stage: 2
  left:
    lace: left
    p: 0.05
    offset: [1.3877787807814457e-17, 0.2799999994039536, 0.44999997615814213]
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset: [-1.3877787807814457e-17, -0.2799999994039536, 0.4500000357627869]
    dw: 0.0
- name: turn round each other 5/8
  stage: 2
  left:
    lace: left
    p: 0.05
    offset: [-0.1202081523360518, 0.23020815220566665, 0.4500000357627869]
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset: [0.12020815187039051, -0.23020815220566665, 0.44999997615814213]
    dw: 0.0
- name: turn round each other 6/8
  stage: 2
  left:
    lace: left
    p: 0.05
    offset: [-0.17, 0.10999999940395358, 0.44999997615814213]
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset: [0.17, -0.10999999940395358, 0.44999997615814213]
    dw: 0.0
- name: turn round each other 7/8
  stage: 2
  left:
    lace: left
    p: 0.05
    offset: [-0.12020815280171311, -0.010208153397759531, 0.44999997615814213]
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset: [0.12020815466435826, 0.010208153397759531, 0.4500000357627869]
    dw: 0.0
- name: turn round each other 8/8
  stage: 2
  left:
    lace: left
    p: 0.05
    offset: [-3.72529032621749e-09, -0.06000000059604646, 0.44999997615814213]
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset: [2.7755575615628914e-17, 0.06000000059604646, 0.44999997615814213]
    dw: 0.0
- name: pull apart, the twist down to the shoe
  stage: 2
  left:
    lace: left
    p: 0.05
    offset: [0.0, -0.14000000059604645, 0.24999997615814207]
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset: [-1.862645149230957e-09, 0.14000000059604645, 0.24999997615814207]
    dw: 0.0
