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
    offset: [0.05, -0.1539281417804699, 0.0022194283090522515]
    dw: 0.0
  right:
    lace: right
    p: 0.16
    offset: [-0.05, 0.1539281417804699, 0.0022194283090522515]
    dw: 0.0
- name: go towards the shoe
  stage: 1
  left:
    lace: left
    p: 0.16
    offset: [0.05, -0.07876755476421993, -0.03777814759590009]
    dw: 0.0
  right:
    lace: right
    p: 0.16
    offset: [-0.05, 0.07876755476421993, -0.03777814759590009]
    dw: 0.0
- name: push into the lace
  stage: 1
  left:
    lace: left
    p: 0.2
    offset: [-0.12000000000000001, -0.07840366098056281, 0.0022224044501341633]
    dw: 0.0
  right:
    lace: right
    p: 0.2
    offset: [0.12000000000000001, 0.07840366098056281, 0.0022224044501341633]
    dw: 0.0
- name: lift the lace
  stage: 1
  left:
    lace: left
    p: 0.27
    offset: [0.035907011722250984, -0.0794557281619761, 0.2000629074214842]
    dw: 0.0
  right:
    lace: right
    p: 0.27
    offset: [-0.03595721462552649, 0.07940626068144488, 0.1999909020572802]
    dw: 0.0
- name: lift
  stage: 2
  left:
    lace: left
    p: 0.27
    offset: [0.236270677043325, 0.018151452846749627, -0.006165824156395439]
    dw: 0.1
  right:
    lace: right
    p: 0.27
    offset: [-0.1362260155459929, 0.08164931244402357, 0.09367661006087624]
    dw: 0.0
- name: come together
  stage: 2
  left:
    lace: left
    p: 0.14
    offset: [0.002165832748369248, 0.09013751690547148, 0.03679840111557742]
    dw: 0.0
  right:
    lace: right
    p: 0.32
    offset: [-0.030642282060408997, -0.047436682311288336, -0.015536720148559668]
    dw: 0.0
- name: close left gripper
  stage: 2
  left:
    lace: left
    p: 0.21
    offset: [-0.023546086339450073, 0.01960278960509374, 0.04100763736928492]
    dw: -0.1
  right:
    lace: right
    p: 0.32
    offset: [-0.01591588145360466, 0.043133623315543504, -0.0278403307703613]
    dw: 0.0
- name: align for 2nd lace 1
  stage: 2
  left:
    lace: left
    p: 0.23
    offset: [-0.029746852610483446, -0.09352795057836966, 0.11028741558926947]
    dw: 0.0
  right:
    lace: right
    p: 0.33
    offset: [-0.06325217565612361, 0.044811051239109445, -0.07847318209040166]
    dw: 0.0
- name: align for 2nd lace 2
  stage: 2
  left:
    lace: left
    p: 0.37
    offset: [0.003198067607136673, -0.045768079088856564, 0.02053855260101889]
    dw: 0.0
  right:
    lace: right
    p: 0.15
    offset: [0.029979896511316703, -0.1405973308968042, -0.053655971904096655]
    dw: 0.1
- name: close right gripper
  stage: 2
  left:
    lace: left
    p: 0.37
    offset: [0.013999700559149203, -0.044168453629519266, -0.029617240778091247]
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
    p: 0.33
    offset: [-0.015016280231293283, -0.143052317911643, -0.07982832567578246]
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
    offset: [-0.13111627861171965, -0.24784192598375981, -0.11767730243793872]
    dw: 0.0
  right:
    lace: left
    p: 0.55
    offset: [-5.0138872453645705e-05, 0.3515264419208817, -0.05642342544892309]
    dw: 0.0
