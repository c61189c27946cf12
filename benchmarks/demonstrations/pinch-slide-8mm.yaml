name: pinch-slide-8mm
kind: closed-loop
backend: mujoco
description: 'mujoco-pinch-closed-loop with the fingers opened 8 mm as the grippers go to the circle round the shoe top and
  closed 8 mm as they pull apart, so that a pinched lace may slide between them through the turn as a hooked one does (docs/results.md,
  ''Pinch grasps and the bow''''s loops''). A first throw with pinch grasps, then the bow''s two loops (issue 27; docs/scene-model.md,
  "Grasping a lace"). Stage 1: each gripper opens to 6 cm, straddles its lace where it hangs p = 0.8 m from the anchor (60
  % along the fingers), closes on it and lifts it out from the shoe and up, in three moves, so the slack lace between the
  anchor and the pinch falls below the gripper instead of onto it. Stage 2 is mujoco-closed-loop''s first throw, unchanged;
  the laces stay pinched through it. Stage 3 brings both pinches over the knot, 0.1 m higher and 0.05 m apart along x, so
  each lace leaves the knot, runs up to its gripper and hangs back down through the knot: the bow''s loops (''bunny ears''),
  held. Per move and arm: the gripper goes to the point p metres along `lace` (from its anchor, as seen when the move starts)
  plus `offset` (world frame, m), and changes its width by dw.'
moves:
- name: open the fingers and go down
  stage: 1
  left:
    lace: left
    p: 0.8
    offset:
    - 0.0
    - -0.15
    - 0.25
    dw: 0.05
  right:
    lace: right
    p: 0.8
    offset:
    - -0.0
    - 0.15
    - 0.25
    dw: 0.05
- name: stand off the lace
  stage: 1
  left:
    lace: left
    p: 0.8
    offset:
    - 0.0
    - -0.15
    - -0.011
    dw: 0.0
  right:
    lace: right
    p: 0.8
    offset:
    - -0.0
    - 0.15
    - -0.011
    dw: 0.0
- name: straddle the lace
  stage: 1
  left:
    lace: left
    p: 0.8
    offset:
    - -0.0
    - -0.0804
    - -0.0114
    dw: 0.0
  right:
    lace: right
    p: 0.8
    offset:
    - 0.0
    - 0.0804
    - -0.0114
    dw: 0.0
- name: pinch the lace
  stage: 1
  left:
    lace: left
    p: 0.8
    offset:
    - -0.0
    - -0.0804
    - -0.0114
    dw: -0.06
  right:
    lace: right
    p: 0.8
    offset:
    - 0.0
    - 0.0804
    - -0.0114
    dw: -0.06
- name: lift the lace out from the shoe
  stage: 1
  left:
    lace: left
    p: 0.8
    offset:
    - 0.0
    - -0.25
    - 0.273333
    dw: 0.0
  right:
    lace: right
    p: 0.8
    offset:
    - -0.0
    - 0.25
    - 0.273333
    dw: 0.0
- name: lift it higher
  stage: 1
  left:
    lace: left
    p: 0.8
    offset:
    - 0.0
    - 0.0
    - 0.273333
    dw: 0.0
  right:
    lace: right
    p: 0.8
    offset:
    - -0.0
    - -0.0
    - 0.273333
    dw: 0.0
- name: lift it above the shoe
  stage: 1
  left:
    lace: left
    p: 0.8
    offset:
    - 0.0
    - 0.0
    - 0.273333
    dw: 0.0
  right:
    lace: right
    p: 0.8
    offset:
    - -0.0
    - -0.0
    - 0.273333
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
    dw: 0.008
  right:
    lace: right
    p: 0.05
    offset:
    - 0.0
    - 0.06000000000000001
    - 0.45000000000000007
    dw: 0.008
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
- name: pull apart, the twist down to the shoe
  stage: 2
  left:
    lace: left
    p: 0.05
    offset:
    - 0.0
    - -0.14
    - 0.25
    dw: -0.008
  right:
    lace: right
    p: 0.05
    offset:
    - 0.0
    - 0.14
    - 0.25
    dw: -0.008
- name: bring the loops over the knot
  stage: 3
  left:
    lace: left
    p: 0.05
    offset:
    - 0.05
    - -0.01
    - 0.35
    dw: 0.0
  right:
    lace: right
    p: 0.05
    offset:
    - -0.05
    - 0.01
    - 0.35
    dw: 0.0
