name: drake-closed-loop
kind: closed-loop
backend: drake
description: 'The open-loop demonstration (drake-open-loop) re-expressed relative to the laces from the nominal start on drake
  (benchmarks/derive_closed_loop.py): stage 1 (moves 0-3) tracks, per move and arm, the lace point nearest the gripper''s
  commanded position; stage 2 tracks each arm''s own lace at p = 0.05 m (the end of the lace''s first link, welded to the
  shoe, so the twist is placed relative to where the anchors are; the nearest-point rule would track the part of the lace
  hanging over the fingers, which slides). Per move and arm, the gripper goes to the point p metres along `lace` (from its
  anchor, as seen when the move starts) plus `offset` (world frame, m), and changes its width by dw. From the nominal condition
  it commands the same targets as the open-loop demonstration.'
moves:
- name: tilt up and align
  stage: 1
  left:
    lace: left
    p: 0.16
    offset: [0.05, -0.1529848850386256, 0.0020735492495479457]
    dw: 0.0
  right:
    lace: right
    p: 0.16
    offset: [-0.05, 0.1529848850386256, 0.0020735492495479457]
    dw: 0.0
- name: go towards the shoe
  stage: 1
  left:
    lace: left
    p: 0.16
    offset: [0.05, -0.07798488442787183, -0.037926450750452034]
    dw: 0.0
  right:
    lace: right
    p: 0.16
    offset: [-0.05, 0.07798488442787183, -0.037926450750452034]
    dw: 0.0
- name: push into the lace
  stage: 1
  left:
    lace: left
    p: 0.2
    offset: [-0.12000000000000001, -0.07798488494515457, 0.0020735492495479457]
    dw: 0.0
  right:
    lace: right
    p: 0.2
    offset: [0.12000000000000001, 0.07798488494515457, 0.0020735492495479457]
    dw: 0.0
- name: lift the lace
  stage: 1
  left:
    lace: left
    p: 0.27
    offset: [0.036450769719277756, -0.07927756985675552, 0.1994205140631724]
    dw: 0.0
  right:
    lace: right
    p: 0.27
    offset: [-0.036496036680663105, 0.07921525272103641, 0.19934684304429684]
    dw: 0.0
- name: lift both laces to 1.05 m
  stage: 2
  left:
    lace: left
    p: 0.05
    offset: [-0.12, -0.105, 0.45000000000000007]
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset: [0.12, 0.105, 0.45000000000000007]
    dw: 0.0
- name: to the circle round the shoe top
  stage: 2
  left:
    lace: left
    p: 0.05
    offset: [0.0, -0.06000000000000001, 0.45000000000000007]
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset: [0.0, 0.06000000000000001, 0.45000000000000007]
    dw: 0.0
- name: turn round each other 1/8
  stage: 2
  left:
    lace: left
    p: 0.05
    offset: [0.1202081528017131, -0.010208152801713083, 0.45000000000000007]
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset: [-0.1202081528017131, 0.010208152801713083, 0.45000000000000007]
    dw: 0.0
- name: turn round each other 2/8
  stage: 2
  left:
    lace: left
    p: 0.05
    offset: [0.17, 0.11, 0.45000000000000007]
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset: [-0.17, -0.11, 0.45000000000000007]
    dw: 0.0
- name: turn round each other 3/8
  stage: 2
  left:
    lace: left
    p: 0.05
    offset: [0.1202081528017131, 0.23020815280171308, 0.45000000000000007]
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset: [-0.1202081528017131, -0.23020815280171308, 0.45000000000000007]
    dw: 0.0
- name: turn round each other 4/8
  stage: 2
  left:
    lace: left
    p: 0.05
    offset: [1.3877787807814457e-17, 0.28, 0.45000000000000007]
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset: [-1.3877787807814457e-17, -0.28, 0.45000000000000007]
    dw: 0.0
- name: turn round each other 5/8
  stage: 2
  left:
    lace: left
    p: 0.05
    offset: [-0.12020815280171308, 0.23020815280171308, 0.45000000000000007]
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset: [0.12020815280171308, -0.23020815280171308, 0.45000000000000007]
    dw: 0.0
- name: turn round each other 6/8
  stage: 2
  left:
    lace: left
    p: 0.05
    offset: [-0.17, 0.11000000000000003, 0.45000000000000007]
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset: [0.17, -0.11000000000000003, 0.45000000000000007]
    dw: 0.0
- name: turn round each other 7/8
  stage: 2
  left:
    lace: left
    p: 0.05
    offset: [-0.12020815280171311, -0.010208152801713083, 0.45000000000000007]
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset: [0.12020815280171311, 0.010208152801713083, 0.45000000000000007]
    dw: 0.0
- name: turn round each other 8/8
  stage: 2
  left:
    lace: left
    p: 0.05
    offset: [-2.7755575615628914e-17, -0.06000000000000001, 0.45000000000000007]
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset: [2.7755575615628914e-17, 0.06000000000000001, 0.45000000000000007]
    dw: 0.0
- name: pull apart, the twist down to the shoe
  stage: 2
  left:
    lace: left
    p: 0.05
    offset: [0.0, -0.14, 0.30000000000000004]
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset: [0.0, 0.14, 0.30000000000000004]
    dw: 0.0
