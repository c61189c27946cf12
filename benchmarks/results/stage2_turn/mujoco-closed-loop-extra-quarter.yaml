name: mujoco-closed-loop-extra-quarter
kind: closed-loop
backend: mujoco
description: 'The open-loop demonstration (mujoco-open-loop) re-expressed relative
  to the laces: stage 1 (moves 0-3) is mujoco-closed-loop''s, unchanged; stage 2 is
  re-expressed from the nominal condition with each arm tracking its own lace at p
  = 0.05 m (the end of the lace''s first link, welded to the shoe, so the twist is
  placed relative to where the anchors are; ClosedLoopPolicy.from_open_loop''s rule,
  the nearest lace point, tracks the point of the lace that happens to hang over the
  fingers, and that point slides as the lace slides over them): per move and arm,
  the gripper goes to the point p metres along `lace` (from its anchor, as seen when
  the move starts) plus `offset` (world frame, m), and changes its width by dw. From
  the nominal condition it commands the same targets as the open-loop demonstration.'
moves:
- name: tilt up and align
  stage: 1
  left:
    lace: left
    p: 0.16
    offset:
    - 0.05
    - -0.15321808984180843
    - 0.0022223789997743992
    dw: 0.0
  right:
    lace: right
    p: 0.16
    offset:
    - -0.05
    - 0.15321808984180843
    - 0.0022223789997743992
    dw: 0.0
- name: go towards the shoe
  stage: 1
  left:
    lace: left
    p: 0.16
    offset:
    - 0.05
    - -0.07821808975585026
    - -0.03777762099248316
    dw: 0.0
  right:
    lace: right
    p: 0.16
    offset:
    - -0.05
    - 0.07821808975585026
    - -0.03777762099248316
    dw: 0.0
- name: push into the lace
  stage: 1
  left:
    lace: left
    p: 0.2
    offset:
    - -0.12000000000000001
    - -0.07821809005611685
    - 0.0022223790231783447
    dw: 0.0
  right:
    lace: right
    p: 0.2
    offset:
    - 0.12000000000000001
    - 0.07821809005611685
    - 0.0022223790231783447
    dw: 0.0
- name: lift the lace
  stage: 1
  left:
    lace: left
    p: 0.27
    offset:
    - 0.03591916335771543
    - -0.07964938822040768
    - 0.2000629489657833
    dw: 0.0
  right:
    lace: right
    p: 0.27
    offset:
    - -0.03596729042183945
    - 0.07959347590543273
    - 0.19999103915053085
    dw: 0.0
- name: lift both laces to 1.05 m
  stage: 2
  left:
    lace: left
    p: 0.05
    offset:
    - -0.12
    - -0.105
    - 0.45000000000000007
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset:
    - 0.12
    - 0.105
    - 0.45000000000000007
    dw: 0.0
- name: to the circle round the shoe top
  stage: 2
  left:
    lace: left
    p: 0.05
    offset:
    - 0.0
    - -0.06000000000000001
    - 0.45000000000000007
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset:
    - 0.0
    - 0.06000000000000001
    - 0.45000000000000007
    dw: 0.0
- name: turn round each other 1/8
  stage: 2
  left:
    lace: left
    p: 0.05
    offset:
    - 0.1202081528017131
    - -0.010208152801713083
    - 0.45000000000000007
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset:
    - -0.1202081528017131
    - 0.010208152801713083
    - 0.45000000000000007
    dw: 0.0
- name: turn round each other 2/8
  stage: 2
  left:
    lace: left
    p: 0.05
    offset:
    - 0.17
    - 0.11
    - 0.45000000000000007
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset:
    - -0.17
    - -0.11
    - 0.45000000000000007
    dw: 0.0
- name: turn round each other 3/8
  stage: 2
  left:
    lace: left
    p: 0.05
    offset:
    - 0.1202081528017131
    - 0.23020815280171308
    - 0.45000000000000007
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset:
    - -0.1202081528017131
    - -0.23020815280171308
    - 0.45000000000000007
    dw: 0.0
- name: turn round each other 4/8
  stage: 2
  left:
    lace: left
    p: 0.05
    offset:
    - 1.3877787807814457e-17
    - 0.28
    - 0.45000000000000007
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset:
    - -1.3877787807814457e-17
    - -0.28
    - 0.45000000000000007
    dw: 0.0
- name: turn round each other 5/8
  stage: 2
  left:
    lace: left
    p: 0.05
    offset:
    - -0.12020815280171308
    - 0.23020815280171308
    - 0.45000000000000007
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset:
    - 0.12020815280171308
    - -0.23020815280171308
    - 0.45000000000000007
    dw: 0.0
- name: turn round each other 6/8
  stage: 2
  left:
    lace: left
    p: 0.05
    offset:
    - -0.17
    - 0.11000000000000003
    - 0.45000000000000007
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset:
    - 0.17
    - -0.11000000000000003
    - 0.45000000000000007
    dw: 0.0
- name: turn round each other 7/8
  stage: 2
  left:
    lace: left
    p: 0.05
    offset:
    - -0.12020815280171311
    - -0.010208152801713083
    - 0.45000000000000007
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset:
    - 0.12020815280171311
    - 0.010208152801713083
    - 0.45000000000000007
    dw: 0.0
- name: turn round each other 8/8
  stage: 2
  left:
    lace: left
    p: 0.05
    offset:
    - -2.7755575615628914e-17
    - -0.06000000000000001
    - 0.45000000000000007
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset:
    - 2.7755575615628914e-17
    - 0.06000000000000001
    - 0.45000000000000007
    dw: 0.0
- name: turn round each other 9/8
  stage: 2
  left:
    lace: left
    p: 0.05
    offset:
    - 0.1202081528017131
    - -0.010208152801713083
    - 0.45000000000000007
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset:
    - -0.1202081528017131
    - 0.010208152801713083
    - 0.45000000000000007
    dw: 0.0
- name: turn round each other 10/8
  stage: 2
  left:
    lace: left
    p: 0.05
    offset:
    - 0.17
    - 0.11
    - 0.45000000000000007
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset:
    - -0.17
    - -0.11
    - 0.45000000000000007
    dw: 0.0
- name: pull apart, the twist down to the shoe
  stage: 2
  left:
    lace: left
    p: 0.05
    offset:
    - 0.0
    - -0.14
    - 0.25
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset:
    - 0.0
    - 0.14
    - 0.25
    dw: 0.0
