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
    offset: [0.05, -0.15298489683568653, 0.002073535919189351]
    dw: 0.0
  right:
    lace: right
    p: 0.16
    offset: [-0.05, 0.15298489683568653, 0.002073535919189351]
    dw: 0.0
- name: go towards the shoe
  stage: 1
  left:
    lace: left
    p: 0.16
    offset: [0.05, -0.07798488082822172, -0.03792646408081052]
    dw: 0.0
  right:
    lace: right
    p: 0.16
    offset: [-0.05, 0.07798488082822172, -0.03792646408081052]
    dw: 0.0
- name: push into the lace
  stage: 1
  left:
    lace: left
    p: 0.2
    offset: [-0.12000000000000001, -0.07798486590385434, 0.002073547840118428]
    dw: 0.0
  right:
    lace: right
    p: 0.2
    offset: [0.12000000000000001, 0.07798486590385434, 0.002073547840118428]
    dw: 0.0
- name: lift the lace
  stage: 1
  left:
    lace: left
    p: 0.27
    offset: [0.03585935181553408, -0.07978351521665411, 0.19988366024677756]
    dw: 0.0
  right:
    lace: right
    p: 0.27
    offset: [-0.035901393385927724, 0.07971420304064222, 0.19981221283043327]
    dw: 0.0
- name: lift
  stage: 2
  left:
    lace: left
    p: 0.23
    offset: [0.21445705440891671, 0.014305617068905152, -0.03315890622952378]
    dw: 0.1
  right:
    lace: right
    p: 0.23
    offset: [-0.11438286982761443, 0.08543517093097955, 0.06672303326545903]
    dw: 0.0
- name: come together
  stage: 2
  left:
    lace: left
    p: 0.14
    offset: [0.0028928516401133114, 0.09030063132236989, 0.03791936143564012]
    dw: 0.0
  right:
    lace: right
    p: 0.32
    offset: [-0.029919524455066203, -0.0404311241570377, -0.02198222328710231]
    dw: 0.0
- name: close left gripper
  stage: 2
  left:
    lace: left
    p: 0.43
    offset: [0.0004178693310067788, -0.0450867233751024, -0.030535148818734204]
    dw: -0.1
  right:
    lace: right
    p: 0.33
    offset: [-0.011507312836446945, 0.04529529255795921, -0.029665476120508405]
    dw: 0.0
- name: align for 2nd lace 1
  stage: 2
  left:
    lace: left
    p: 0.42
    offset: [0.0030154687302681865, -0.14862249575122763, 0.02228339414824465]
    dw: 0.0
  right:
    lace: right
    p: 0.33
    offset: [-0.06137082436828167, 0.045752479400763685, -0.07984626256080118]
    dw: 0.0
- name: align for 2nd lace 2
  stage: 2
  left:
    lace: left
    p: 0.37
    offset: [-0.003268814493160341, -0.0478093527426396, 0.01851564708003739]
    dw: 0.0
  right:
    lace: right
    p: 0.15
    offset: [0.012805402502794778, -0.14566912189700276, -0.06581801814987409]
    dw: 0.1
- name: close right gripper
  stage: 2
  left:
    lace: left
    p: 0.38
    offset: [-0.0005293493204264199, -0.04303232313140848, -0.029730634200384576]
    dw: 0.0
  right:
    lace: left
    p: 0.0
    offset: [-0.03, 0.024999999999999967, 0.010000000000000009]
    dw: -0.1
- name: final pull 1
  stage: 2
  left:
    lace: left
    p: 0.37
    offset: [-0.00911139498524259, -0.1430235760008846, -0.07789592106162913]
    dw: 0.0
  right:
    lace: left
    p: 0.0
    offset: [-0.03, 0.12499999999999997, 0.10999999999999999]
    dw: 0.0
- name: final pull 2
  stage: 2
  left:
    lace: left
    p: 0.31
    offset: [-0.11840947813776373, -0.25703993758846744, -0.12895334796000135]
    dw: 0.0
  right:
    lace: left
    p: 0.6
    offset: [-0.00506684623658657, 0.3470154197514057, -0.049847211837768635]
    dw: 0.0
