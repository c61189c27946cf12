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
    offset: [0.03628770157009552, -0.0794931692220095, 0.19963200879953236]
    dw: 0.0
  right:
    lace: right
    p: 0.27
    offset: [-0.03633619685240873, 0.0794374912429538, 0.1995590872655394]
    dw: 0.0
- name: lift
  stage: 2
  left:
    lace: left
    p: 0.27
    offset: [0.23612626649176782, 0.015483719451593742, -0.007565196632854487]
    dw: 0.1
  right:
    lace: right
    p: 0.27
    offset: [-0.13608460186015692, 0.08430727693250156, 0.09227701592424808]
    dw: 0.0
- name: come together
  stage: 2
  left:
    lace: left
    p: 0.14
    offset: [0.002410690883773811, 0.08934208987796226, 0.036962798640857386]
    dw: 0.0
  right:
    lace: right
    p: 0.32
    offset: [-0.030238976740367414, -0.04175409690807064, -0.01944237966630924]
    dw: 0.0
- name: close left gripper
  stage: 2
  left:
    lace: left
    p: 0.21
    offset: [-0.024020608476780295, 0.019706377075220605, 0.040651408591776184]
    dw: -0.1
  right:
    lace: right
    p: 0.33
    offset: [-0.016007767520924872, 0.04332708693348174, -0.028308083482461055]
    dw: 0.0
- name: align for 2nd lace 1
  stage: 2
  left:
    lace: left
    p: 0.27
    offset: [-0.04178486262548528, -0.12634340118355755, 0.09570093059459361]
    dw: 0.0
  right:
    lace: right
    p: 0.33
    offset: [-0.06244802382201569, 0.04544008002557787, -0.07901721828296848]
    dw: 0.0
- name: align for 2nd lace 2
  stage: 2
  left:
    lace: left
    p: 0.32
    offset: [-0.001391743374723045, -0.04371741317947632, 0.022522594720213562]
    dw: 0.0
  right:
    lace: right
    p: 0.15
    offset: [0.012002183082883436, -0.14601826746862598, -0.0655892800457537]
    dw: 0.1
- name: close right gripper
  stage: 2
  left:
    lace: left
    p: 0.33
    offset: [0.00010351104467484773, -0.04364615030909223, -0.028903876196156753]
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
    offset: [-0.0037664910626280385, -0.14303417002632332, -0.08070031706555825]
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
    p: 0.3
    offset: [-0.11690650061400608, -0.2427533304473438, -0.13408706585777186]
    dw: 0.0
  right:
    lace: left
    p: 0.55
    offset: [-0.0016042135660782678, 0.35516218044315506, -0.048101133362367765]
    dw: 0.0
