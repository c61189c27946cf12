name: mujoco-pinch-closed-loop-cma-mean
kind: closed-loop
backend: mujoco
description: CMA-ES (mean) from mujoco-pinch-closed-loop, stage 2, 10 generations, 400 episodes, seed 0.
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
    p: 0.035230723213845384
    offset: [-0.12682758575997774, -0.0985340603928739, 0.4589233407054945]
    dw: -0.01224161309818078
  right:
    lace: right
    p: 0.03498061360805848
    offset: [0.12115826853344794, 0.10494506977706483, 0.4852740908938576]
    dw: -0.008218616547147374
- name: to the circle round the shoe top
  stage: 2
  left:
    lace: left
    p: 0.040464604222258956
    offset: [-0.006735576608519705, -0.07990521311988871, 0.430586983305189]
    dw: 0.00432605069547849
  right:
    lace: right
    p: 0.03604177161776778
    offset: [0.019316389241579798, 0.054267907377277866, 0.4387747061054252]
    dw: 0.008458385450116027
- name: turn round each other 1/8
  stage: 2
  left:
    lace: left
    p: 0.02343409818330517
    offset: [0.13780300876744173, -0.01019141389958159, 0.45425194698209503]
    dw: 0.015879127196929434
  right:
    lace: right
    p: 0.031060872822078284
    offset: [-0.11956206893782913, 0.01874535688080804, 0.45071722261534236]
    dw: -3.056623426993981e-05
- name: turn round each other 2/8
  stage: 2
  left:
    lace: left
    p: 0.07208453430697875
    offset: [0.15670265168324932, 0.12175375548055474, 0.44031991908601587]
    dw: -0.006078341860768985
  right:
    lace: right
    p: 0.02244462407459216
    offset: [-0.15649961940542392, -0.08662146117200838, 0.4551135599435723]
    dw: -0.00751545074882347
- name: turn round each other 3/8
  stage: 2
  left:
    lace: left
    p: 0.07189669561320053
    offset: [0.12154273876535752, 0.22221409808192719, 0.45642891703177185]
    dw: 0.027414632443664787
  right:
    lace: right
    p: 0.03211728740659091
    offset: [-0.11470198203664914, -0.23384930865421175, 0.4420400076549271]
    dw: 0.004227553159553029
- name: turn round each other 4/8
  stage: 2
  left:
    lace: left
    p: 0.0528562164714178
    offset: [0.004183540504389132, 0.28178749880003545, 0.4458517704924971]
    dw: -0.01683887468499738
  right:
    lace: right
    p: 0.03357222915201696
    offset: [-0.03525499504544319, -0.2674390631870271, 0.46128493389717634]
    dw: 0.02099425881463028
- name: turn round each other 5/8
  stage: 2
  left:
    lace: left
    p: 0.025227380300163676
    offset: [-0.11595094938819372, 0.24494746341633916, 0.44882277731338255]
    dw: 0.01685319788300709
  right:
    lace: right
    p: 0.03199058771816389
    offset: [0.10278478208694906, -0.2324828276008681, 0.46008331091641114]
    dw: 0.011391580755460737
- name: turn round each other 6/8
  stage: 2
  left:
    lace: left
    p: 0.025291086269912565
    offset: [-0.17989633685222253, 0.09985350019172802, 0.47776049117096764]
    dw: -0.0016810272763029832
  right:
    lace: right
    p: 0.08897549955569038
    offset: [0.15514996509687928, -0.11147280012839261, 0.44633252970400805]
    dw: 0.014300603769563658
- name: turn round each other 7/8
  stage: 2
  left:
    lace: left
    p: 0.05265335721815713
    offset: [-0.1365787766655984, -0.002719953064968929, 0.4460465385808765]
    dw: -0.0001350854680842453
  right:
    lace: right
    p: 0.030578887669763823
    offset: [0.13571631938765608, 0.014357747199125958, 0.44415430117615107]
    dw: -0.0047848679454338535
- name: turn round each other 8/8
  stage: 2
  left:
    lace: left
    p: 0.06372872302909667
    offset: [0.00491874727062234, -0.07626355321227989, 0.4297499348008387]
    dw: -0.04572844950289118
  right:
    lace: right
    p: 0.0540418800876487
    offset: [0.014127300217278002, 0.03221541947544591, 0.45519775336312646]
    dw: 0.03793615958404965
- name: pull apart, the twist down to the shoe
  stage: 2
  left:
    lace: left
    p: 0.061700093542682334
    offset: [0.009860164960899434, -0.14084193452483795, 0.2670743257499459]
    dw: -0.01087597508156353
  right:
    lace: right
    p: 0.027861073919887316
    offset: [-0.020007175350834797, 0.1431145923697091, 0.279338643181832]
    dw: -0.0163023115053527
