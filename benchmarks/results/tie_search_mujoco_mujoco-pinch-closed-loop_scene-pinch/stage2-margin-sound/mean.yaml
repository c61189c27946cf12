name: mujoco-pinch-closed-loop-cma-mean
kind: closed-loop
backend: mujoco
description: CMA-ES (mean) from mujoco-pinch-closed-loop, stage 2, 10 generations, 1600 episodes, seed 0.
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
    p: 0.06646289854714584
    offset: [-0.10036314282355215, -0.10069248555746388, 0.46079794156263837]
    dw: 0.0011235425051698857
  right:
    lace: right
    p: 0.05087171106205217
    offset: [0.13486134507214942, 0.09706012460462617, 0.47076479581397734]
    dw: 0.017725901979875273
- name: to the circle round the shoe top
  stage: 2
  left:
    lace: left
    p: 0.02623680437868084
    offset: [0.01380702449742422, -0.06715108510043764, 0.4501779258116768]
    dw: -0.0006936319939117045
  right:
    lace: right
    p: 0.055448316481500615
    offset: [0.016954529543111177, 0.06863296498926241, 0.4369435809674666]
    dw: -0.022442979614295193
- name: turn round each other 1/8
  stage: 2
  left:
    lace: left
    p: 0.032435493712514724
    offset: [0.09678538451640994, 0.007246821003611056, 0.48610177465513243]
    dw: -0.0018661498274601957
  right:
    lace: right
    p: 0.01900772972610656
    offset: [-0.10127165754843329, 0.011633970543001766, 0.4437660587943501]
    dw: 0.012039606794528977
- name: turn round each other 2/8
  stage: 2
  left:
    lace: left
    p: 0.06639073341426385
    offset: [0.16820736975096293, 0.11586205049883193, 0.46498507883414075]
    dw: -0.016311450606555172
  right:
    lace: right
    p: 0.023702611792563163
    offset: [-0.19877489489582495, -0.08852216303974399, 0.44744572755922457]
    dw: -0.013205116718191698
- name: turn round each other 3/8
  stage: 2
  left:
    lace: left
    p: 0.049245335354679044
    offset: [0.1281397941623616, 0.23507397214774467, 0.4707982223697539]
    dw: 0.0006651574545832432
  right:
    lace: right
    p: 0.04785402826743482
    offset: [-0.12662550413671025, -0.22479660026405346, 0.4539678706593201]
    dw: 0.001113183222403023
- name: turn round each other 4/8
  stage: 2
  left:
    lace: left
    p: 0.039596317028872514
    offset: [0.002858640839675487, 0.31864555370214603, 0.45653220930457605]
    dw: -0.014645942067094948
  right:
    lace: right
    p: 0.020346201958791516
    offset: [-0.02351621281397962, -0.2590533997471371, 0.46775925273165864]
    dw: 0.005484318215662246
- name: turn round each other 5/8
  stage: 2
  left:
    lace: left
    p: 0.04924114392422435
    offset: [-0.11473296099251076, 0.2347555844221509, 0.45850704529608416]
    dw: 0.035605522908858135
  right:
    lace: right
    p: 0.07055424028718409
    offset: [0.13509939464283036, -0.25320534379576765, 0.4506593724622267]
    dw: 0.011439709822994021
- name: turn round each other 6/8
  stage: 2
  left:
    lace: left
    p: 0.03233625014754428
    offset: [-0.1536894292362197, 0.10223069213289405, 0.43931760864095515]
    dw: 0.006226486320880406
  right:
    lace: right
    p: 0.06344218538760586
    offset: [0.15555796088744125, -0.10586308535310117, 0.4494790692029755]
    dw: 0.021363083537944402
- name: turn round each other 7/8
  stage: 2
  left:
    lace: left
    p: 0.04569121932248677
    offset: [-0.09812101681745558, -0.003702767003136558, 0.4450885046049479]
    dw: 0.003567973378461458
  right:
    lace: right
    p: 0.028209292572649126
    offset: [0.13297080072105302, -0.002361454747101645, 0.4354848184718224]
    dw: -0.022401042691618505
- name: turn round each other 8/8
  stage: 2
  left:
    lace: left
    p: 0.07050198627620338
    offset: [0.0077041747659177375, -0.09157871021611734, 0.4564933166972519]
    dw: 0.009885069740109461
  right:
    lace: right
    p: 0.05951448288048099
    offset: [0.016793474746188357, 0.05316252715603473, 0.44701571441556115]
    dw: 0.00021387518614296924
- name: pull apart, the twist down to the shoe
  stage: 2
  left:
    lace: left
    p: 0.06441105501017351
    offset: [0.007811296013873085, -0.1530242725033758, 0.2408703106063669]
    dw: -0.008856571398741363
  right:
    lace: right
    p: 0.0754888956933279
    offset: [0.013274704160470292, 0.15798265856703697, 0.26073394422466034]
    dw: -0.014804849878987945
