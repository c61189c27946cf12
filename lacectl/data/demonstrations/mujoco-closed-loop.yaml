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
    offset: [0.05, -0.15321808984180843, 0.0022223789997743992]
    dw: 0.0
  right:
    lace: right
    p: 0.16
    offset: [-0.05, 0.15321808984180843, 0.0022223789997743992]
    dw: 0.0
- name: go towards the shoe
  stage: 1
  left:
    lace: left
    p: 0.16
    offset: [0.05, -0.07821808975585026, -0.03777762099248316]
    dw: 0.0
  right:
    lace: right
    p: 0.16
    offset: [-0.05, 0.07821808975585026, -0.03777762099248316]
    dw: 0.0
- name: push into the lace
  stage: 1
  left:
    lace: left
    p: 0.2
    offset: [-0.12000000000000001, -0.07821809005611685, 0.0022223790231783447]
    dw: 0.0
  right:
    lace: right
    p: 0.2
    offset: [0.12000000000000001, 0.07821809005611685, 0.0022223790231783447]
    dw: 0.0
- name: lift the lace
  stage: 1
  left:
    lace: left
    p: 0.27
    offset: [0.03591916335771543, -0.07964938822040768, 0.2000629489657833]
    dw: 0.0
  right:
    lace: right
    p: 0.27
    offset: [-0.03596729042183945, 0.07959347590543273, 0.19999103915053085]
    dw: 0.0
- name: lift
  stage: 2
  left:
    lace: left
    p: 0.27
    offset: [0.23625806576245606, 0.01768362863579384, -0.006197953651635557]
    dw: 0.1
  right:
    lace: right
    p: 0.27
    offset: [-0.13621501191876895, 0.08210659208814824, 0.09364537049393051]
    dw: 0.0
- name: come together
  stage: 2
  left:
    lace: left
    p: 0.14
    offset: [0.002167248638554428, 0.09013490965623765, 0.03677557650397001]
    dw: 0.0
  right:
    lace: right
    p: 0.32
    offset: [-0.030640012859153874, -0.047262750837277046, -0.015553078873583592]
    dw: 0.0
- name: close left gripper
  stage: 2
  left:
    lace: left
    p: 0.21
    offset: [-0.023435235480291985, 0.019583960015812307, 0.04094843675527671]
    dw: -0.1
  right:
    lace: right
    p: 0.32
    offset: [-0.015922041364416675, 0.043131036373184786, -0.02780264275397315]
    dw: 0.0
- name: align for 2nd lace 1
  stage: 2
  left:
    lace: left
    p: 0.23
    offset: [-0.03001979550314922, -0.09313999189188275, 0.11089413342914489]
    dw: 0.0
  right:
    lace: right
    p: 0.33
    offset: [-0.06326199565493827, 0.044834942351052925, -0.07845817556909496]
    dw: 0.0
- name: align for 2nd lace 2
  stage: 2
  left:
    lace: left
    p: 0.37
    offset: [-0.0011727329815238302, -0.04597169237256889, 0.02171943095558837]
    dw: 0.0
  right:
    lace: right
    p: 0.15
    offset: [0.030006118538718735, -0.13549153739260947, -0.05279343812299009]
    dw: 0.1
- name: close right gripper
  stage: 2
  left:
    lace: left
    p: 0.37
    offset: [-0.0027349728140284163, -0.04299376625191263, -0.02703287468981086]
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
    offset: [-0.001632099180824395, -0.1429099511154916, -0.07638199945389779]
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
    offset: [-0.14526404444735203, -0.2494985521810103, -0.0904274825851713]
    dw: 0.0
  right:
    lace: left
    p: 0.59
    offset: [0.00011768292209053677, 0.35199375026520074, -0.037376619919949894]
    dw: 0.0
