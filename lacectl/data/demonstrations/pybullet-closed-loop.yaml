name: pybullet-closed-loop
kind: closed-loop
backend: pybullet
description: 'The open-loop demonstration (pybullet-open-loop) re-expressed relative to the laces with ClosedLoopPolicy.from_open_loop
  from the nominal condition: per move and arm, the gripper goes to the point p metres along `lace` (from its anchor at the
  shoe, as seen when the move starts) plus `offset` (world frame, m), and changes its width by dw. Each arm tracks the lace
  point nearest its commanded position at the start of the move. From the nominal condition it commands the same targets as
  the open-loop demonstration (to 1 micrometre); under perturbation the targets follow the laces.'
moves:
- name: tilt up and align
  stage: 1
  left:
    lace: left
    p: 0.16
    offset: [0.05, -0.153237, 0.002073]
    dw: 0.0
  right:
    lace: right
    p: 0.16
    offset: [-0.05, 0.153237, 0.002073]
    dw: 0.0
- name: go towards the shoe
  stage: 1
  left:
    lace: left
    p: 0.16
    offset: [0.05, -0.078566, -0.037929]
    dw: 0.0
  right:
    lace: right
    p: 0.16
    offset: [-0.05, 0.078566, -0.037929]
    dw: 0.0
- name: push into the lace
  stage: 1
  left:
    lace: left
    p: 0.2
    offset: [-0.12, -0.07802, 0.002074]
    dw: 0.0
  right:
    lace: right
    p: 0.2
    offset: [0.12, 0.07802, 0.002074]
    dw: 0.0
- name: lift the lace
  stage: 1
  left:
    lace: left
    p: 0.27
    offset: [0.035845, -0.079549, 0.199886]
    dw: 0.0
  right:
    lace: right
    p: 0.27
    offset: [-0.035886, 0.079477, 0.199814]
    dw: 0.0
- name: lift
  stage: 2
  left:
    lace: left
    p: 0.27
    offset: [0.236471, 0.015151, -0.008245]
    dw: 0.1
  right:
    lace: right
    p: 0.27
    offset: [-0.136431, 0.084555, 0.091613]
    dw: 0.0
- name: come together
  stage: 2
  left:
    lace: left
    p: 0.14
    offset: [0.002891, 0.090303, 0.037918]
    dw: 0.0
  right:
    lace: right
    p: 0.32
    offset: [-0.029945, -0.040649, -0.02192]
    dw: 0.0
- name: close left gripper
  stage: 2
  left:
    lace: left
    p: 0.43
    offset: [0.00042, -0.045067, -0.030558]
    dw: -0.1
  right:
    lace: right
    p: 0.33
    offset: [-0.011508, 0.045295, -0.029665]
    dw: 0.0
- name: align for 2nd lace 1
  stage: 2
  left:
    lace: left
    p: 0.42
    offset: [0.003018, -0.148624, 0.022286]
    dw: 0.0
  right:
    lace: right
    p: 0.33
    offset: [-0.061376, 0.04578, -0.079854]
    dw: 0.0
- name: align for 2nd lace 2
  stage: 2
  left:
    lace: left
    p: 0.37
    offset: [-0.002608, -0.047761, 0.018369]
    dw: 0.0
  right:
    lace: right
    p: 0.15
    offset: [0.012858, -0.145448, -0.065889]
    dw: 0.1
- name: close right gripper
  stage: 2
  left:
    lace: left
    p: 0.38
    offset: [-0.001421, -0.042944, -0.029673]
    dw: 0.0
  right:
    lace: left
    p: 0.0
    offset: [-0.03, 0.025, 0.01]
    dw: -0.1
- name: final pull 1
  stage: 2
  left:
    lace: left
    p: 0.37
    offset: [-0.00928, -0.143107, -0.077678]
    dw: 0.0
  right:
    lace: left
    p: 0.0
    offset: [-0.03, 0.125, 0.11]
    dw: 0.0
- name: final pull 2
  stage: 2
  left:
    lace: left
    p: 0.31
    offset: [-0.119903, -0.257266, -0.128147]
    dw: 0.0
  right:
    lace: left
    p: 0.6
    offset: [-0.005053, 0.34696, -0.049917]
    dw: 0.0
