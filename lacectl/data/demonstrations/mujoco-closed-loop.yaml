name: mujoco-closed-loop
kind: closed-loop
backend: mujoco
description: 'The open-loop demonstration (mujoco-open-loop) re-expressed relative to the laces with ClosedLoopPolicy.from_open_loop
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
    offset: [0.05, -0.15321808519529012, 0.002222379051039225]
    dw: 0.0
  right:
    lace: right
    p: 0.16
    offset: [-0.05, 0.15321808519529012, 0.002222379051039225]
    dw: 0.0
- name: go towards the shoe
  stage: 1
  left:
    lace: left
    p: 0.16
    offset: [0.05, -0.07821808317195034, -0.037777620947116175]
    dw: 0.0
  right:
    lace: right
    p: 0.16
    offset: [-0.05, 0.07821808317195034, -0.037777620947116175]
    dw: 0.0
- name: push into the lace
  stage: 1
  left:
    lace: left
    p: 0.2
    offset: [-0.12000000000000001, -0.07821811542235602, 0.0022223790881711336]
    dw: 0.0
  right:
    lace: right
    p: 0.2
    offset: [0.12000000000000001, 0.07821811542235602, 0.0022223790881711336]
    dw: 0.0
- name: lift the lace
  stage: 1
  left:
    lace: left
    p: 0.27
    offset: [0.03591916288349427, -0.07964937963126281, 0.20006294904605082]
    dw: 0.0
  right:
    lace: right
    p: 0.27
    offset: [-0.03596728994364952, 0.07959346731571051, 0.19999103923302897]
    dw: 0.0
- name: lift
  stage: 2
  left:
    lace: left
    p: 0.27
    offset: [0.23625806594145915, 0.017683638899437998, -0.006197952816308416]
    dw: 0.1
  right:
    lace: right
    p: 0.27
    offset: [-0.13621501208215386, 0.08210658186180236, 0.09364537133121964]
    dw: 0.0
- name: come together
  stage: 2
  left:
    lace: left
    p: 0.14
    offset: [0.0021672487531552986, 0.09013490950708233, 0.03677557649875096]
    dw: 0.0
  right:
    lace: right
    p: 0.32
    offset: [-0.030640012873863996, -0.04726275708791605, -0.015553078466172265]
    dw: 0.0
- name: close left gripper
  stage: 2
  left:
    lace: left
    p: 0.21
    offset: [-0.023435235485119263, 0.019583959853272284, 0.04094843670309567]
    dw: -0.1
  right:
    lace: right
    p: 0.32
    offset: [-0.01592204119822302, 0.043131036376896165, -0.027802642910517594]
    dw: 0.0
- name: align for 2nd lace 1
  stage: 2
  left:
    lace: left
    p: 0.23
    offset: [-0.0300197961291149, -0.09313999118501022, 0.11089413408912152]
    dw: 0.0
  right:
    lace: right
    p: 0.33
    offset: [-0.06326199590864577, 0.04483494221519674, -0.07845817543491962]
    dw: 0.0
- name: align for 2nd lace 2
  stage: 2
  left:
    lace: left
    p: 0.37
    offset: [-0.001172668004486302, -0.04597164752195576, 0.021719416911822775]
    dw: 0.0
  right:
    lace: right
    p: 0.15
    offset: [0.030006187235304092, -0.13549144846548705, -0.05279335239930072]
    dw: 0.1
- name: close right gripper
  stage: 2
  left:
    lace: left
    p: 0.37
    offset: [-0.0027349080848133173, -0.04299374140426658, -0.02703290650559753]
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
    offset: [-0.0016320759600181728, -0.14291003234031946, -0.07638203658021325]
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
    p: 0.29
    offset: [-0.14526403264535087, -0.24949864078535056, -0.09042752851130009]
    dw: 0.0
  right:
    lace: left
    p: 0.59
    offset: [0.00011768339184748539, 0.351993738364614, -0.03737660695773071]
    dw: 0.0
