name: mujoco-pinch-closed-loop-cma-best
kind: closed-loop
backend: mujoco
description: CMA-ES (best) from mujoco-pinch-closed-loop, stage 2, 10 generations, 400 episodes, seed 0.
moves:
- name: open the fingers and go down
  stage: 1
  left:
    lace: left
    p: 0.8
    offset: [0.0, -0.15, 0.25]
    dw: 0.05
  right:
    lace: right
    p: 0.8
    offset: [-0.0, 0.15, 0.25]
    dw: 0.05
- name: stand off the lace
  stage: 1
  left:
    lace: left
    p: 0.8
    offset: [0.0, -0.15, -0.011]
    dw: 0.0
  right:
    lace: right
    p: 0.8
    offset: [-0.0, 0.15, -0.011]
    dw: 0.0
- name: straddle the lace
  stage: 1
  left:
    lace: left
    p: 0.8
    offset: [-0.0, -0.0804, -0.0114]
    dw: 0.0
  right:
    lace: right
    p: 0.8
    offset: [0.0, 0.0804, -0.0114]
    dw: 0.0
- name: pinch the lace
  stage: 1
  left:
    lace: left
    p: 0.8
    offset: [-0.0, -0.0804, -0.0114]
    dw: -0.06
  right:
    lace: right
    p: 0.8
    offset: [0.0, 0.0804, -0.0114]
    dw: -0.06
- name: lift the lace out from the shoe
  stage: 1
  left:
    lace: left
    p: 0.8
    offset: [0.0, -0.25, 0.273333]
    dw: 0.0
  right:
    lace: right
    p: 0.8
    offset: [-0.0, 0.25, 0.273333]
    dw: 0.0
- name: lift it higher
  stage: 1
  left:
    lace: left
    p: 0.8
    offset: [0.0, 0.0, 0.273333]
    dw: 0.0
  right:
    lace: right
    p: 0.8
    offset: [-0.0, -0.0, 0.273333]
    dw: 0.0
- name: lift it above the shoe
  stage: 1
  left:
    lace: left
    p: 0.8
    offset: [0.0, 0.0, 0.273333]
    dw: 0.0
  right:
    lace: right
    p: 0.8
    offset: [-0.0, -0.0, 0.273333]
    dw: 0.0
- name: lift both laces to 1.05 m
  stage: 2
  left:
    lace: left
    p: 0.03863620266612848
    offset: [-0.12364675991557371, -0.09989677336165975, 0.45944249700814166]
    dw: -0.007439466454341275
  right:
    lace: right
    p: 0.037022190520794536
    offset: [0.12672692247430567, 0.09949296804340013, 0.4817535167877427]
    dw: -0.007570468768665951
- name: to the circle round the shoe top
  stage: 2
  left:
    lace: left
    p: 0.04504155047695531
    offset: [-0.00353361340272612, -0.07905903098295292, 0.4263456761259758]
    dw: 0.005508148477894591
  right:
    lace: right
    p: 0.038275610304412504
    offset: [0.0182513151519448, 0.05791008185802156, 0.4406885446474544]
    dw: 0.007826395217773539
- name: turn round each other 1/8
  stage: 2
  left:
    lace: left
    p: 0.0252685298733985
    offset: [0.1292982712944684, -0.010888798317660618, 0.45292329046863083]
    dw: 0.022470807025726312
  right:
    lace: right
    p: 0.03555928952099258
    offset: [-0.1219202989743459, 0.016120462455965205, 0.45110029447288563]
    dw: -0.0011370018893172478
- name: turn round each other 2/8
  stage: 2
  left:
    lace: left
    p: 0.07193755807853865
    offset: [0.15635772818521032, 0.1217736121545855, 0.4394852257583552]
    dw: -0.007102169079075006
  right:
    lace: right
    p: 0.022275518349728546
    offset: [-0.15867240353366102, -0.08638328058941389, 0.4484086357488991]
    dw: -0.00536825202099296
- name: turn round each other 3/8
  stage: 2
  left:
    lace: left
    p: 0.0689940259124055
    offset: [0.12840654863025738, 0.22190961273246443, 0.458583763114296]
    dw: 0.02779559869990155
  right:
    lace: right
    p: 0.034689746569785906
    offset: [-0.11701546005192473, -0.23568422843226955, 0.44626981605445815]
    dw: 0.01318009441590984
- name: turn round each other 4/8
  stage: 2
  left:
    lace: left
    p: 0.05373249867835518
    offset: [0.0039873526633430086, 0.2763594266243491, 0.4462220992609877]
    dw: -0.021330493179888707
  right:
    lace: right
    p: 0.03595904629459856
    offset: [-0.03704086222799376, -0.2643646300427134, 0.46255106957566505]
    dw: 0.01582023312952395
- name: turn round each other 5/8
  stage: 2
  left:
    lace: left
    p: 0.02868490581022314
    offset: [-0.11219646937227402, 0.2512092818410763, 0.45272179216574804]
    dw: 0.020115466164571928
  right:
    lace: right
    p: 0.032204979249504335
    offset: [0.10521607738038755, -0.2286507104860166, 0.4565188769826535]
    dw: 0.009670677800299066
- name: turn round each other 6/8
  stage: 2
  left:
    lace: left
    p: 0.030300983221061846
    offset: [-0.17825302424195927, 0.0955514731874717, 0.47034003448800843]
    dw: -0.011686295518935066
  right:
    lace: right
    p: 0.08163332295812414
    offset: [0.15082278221749482, -0.11744632844980057, 0.4512085273225867]
    dw: 0.01425033802798179
- name: turn round each other 7/8
  stage: 2
  left:
    lace: left
    p: 0.0505966317144472
    offset: [-0.13679266409992502, -0.005747897579644869, 0.44617830663189173]
    dw: -0.0014820750448864784
  right:
    lace: right
    p: 0.030258842056283396
    offset: [0.1424518623073881, 0.00797669460160054, 0.442787611871516]
    dw: 0.001140146614336885
- name: turn round each other 8/8
  stage: 2
  left:
    lace: left
    p: 0.06293906969147688
    offset: [0.005852755185888297, -0.07105630081122322, 0.4299314072278567]
    dw: -0.04408648791669366
  right:
    lace: right
    p: 0.05640682916608647
    offset: [0.017076315380166088, 0.030473324277597975, 0.45670133079984393]
    dw: 0.03652507436851797
- name: pull apart, the twist down to the shoe
  stage: 2
  left:
    lace: left
    p: 0.05862788981508982
    offset: [0.00512652640928841, -0.14391992460829997, 0.2633776050699731]
    dw: -0.002054921245681669
  right:
    lace: right
    p: 0.03329840861594049
    offset: [-0.021944242153209545, 0.14029349511762634, 0.2849573595973924]
    dw: -0.019789826741697755
