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
- name: lift
  stage: 2
  left:
    lace: left
    p: 0.23
    offset: [0.21445706904914968, 0.014305568415761388, -0.03315892183605562]
    dw: 0.1
  right:
    lace: right
    p: 0.23
    offset: [-0.11438284685085488, 0.08543507956099217, 0.06672305229159137]
    dw: 0.0
- name: come together
  stage: 2
  left:
    lace: left
    p: 0.14
    offset: [0.0028928537699877965, 0.09030062775122757, 0.03791937020288161]
    dw: 0.0
  right:
    lace: right
    p: 0.32
    offset: [-0.029919475158599183, -0.0404314978387125, -0.021982177340218567]
    dw: 0.0
- name: close left gripper
  stage: 2
  left:
    lace: left
    p: 0.43
    offset: [0.00041786036315834274, -0.04508672918124053, -0.03053515271312679]
    dw: -0.1
  right:
    lace: right
    p: 0.33
    offset: [-0.011507316352167438, 0.04529527582737371, -0.029665484610461257]
    dw: 0.0
- name: align for 2nd lace 1
  stage: 2
  left:
    lace: left
    p: 0.42
    offset: [0.0030155341725842805, -0.1486225023278962, 0.02228341062568051]
    dw: 0.0
  right:
    lace: right
    p: 0.33
    offset: [-0.06137082032567474, 0.0457524638055488, -0.0798462570381534]
    dw: 0.0
- name: align for 2nd lace 2
  stage: 2
  left:
    lace: left
    p: 0.37
    offset: [-0.003512763269799865, -0.04791615535671831, 0.01860690181908342]
    dw: 0.0
  right:
    lace: right
    p: 0.15
    offset: [0.01280559098796244, -0.14564981147933168, -0.0658300248598549]
    dw: 0.1
- name: close right gripper
  stage: 2
  left:
    lace: left
    p: 0.38
    offset: [-0.0003722397214124401, -0.04262879846645705, -0.029625692672976545]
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
    offset: [-0.009431639999863975, -0.143062479919903, -0.07766223648328308]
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
    offset: [-0.12022604946878586, -0.2576320042596155, -0.12814579468487275]
    dw: 0.0
  right:
    lace: left
    p: 0.6
    offset: [-0.00505848854780197, 0.34703645832836627, -0.04998328924179085]
    dw: 0.0
