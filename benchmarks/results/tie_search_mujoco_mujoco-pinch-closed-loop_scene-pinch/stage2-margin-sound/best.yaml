name: mujoco-pinch-closed-loop-cma-best
kind: closed-loop
backend: mujoco
description: CMA-ES (best) from mujoco-pinch-closed-loop, stage 2, 10 generations, 1600 episodes, seed 0.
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
    p: 0.05483260577220185
    offset: [-0.10445586285267414, -0.10564169631298845, 0.4527502081845533]
    dw: 0.0043551580942448685
  right:
    lace: right
    p: 0.04819420194101198
    offset: [0.1186276152640715, 0.08751753391089705, 0.47211227959097185]
    dw: 0.0063626621630056175
- name: to the circle round the shoe top
  stage: 2
  left:
    lace: left
    p: 0.025916412110277485
    offset: [0.02430431957765089, -0.06636538523134698, 0.44641200780821694]
    dw: -0.008348357897575407
  right:
    lace: right
    p: 0.05610464571137512
    offset: [0.010637767535132767, 0.06288139258501753, 0.4290381731462029]
    dw: -0.013005455979382909
- name: turn round each other 1/8
  stage: 2
  left:
    lace: left
    p: 0.0363616529126849
    offset: [0.0998196186410125, 0.0111189740966158, 0.4690609774324295]
    dw: 0.021058604440131513
  right:
    lace: right
    p: 0.0435165301251776
    offset: [-0.10596307188442657, 0.002585029669104376, 0.43411014624452515]
    dw: 0.021066454264434733
- name: turn round each other 2/8
  stage: 2
  left:
    lace: left
    p: 0.0682435756884553
    offset: [0.17142702079427916, 0.12957930946919427, 0.4562218892938531]
    dw: -0.01520329189701981
  right:
    lace: right
    p: 0.03408480069359705
    offset: [-0.1880696766908608, -0.08958584123191349, 0.4490667956096182]
    dw: -0.01765463371603536
- name: turn round each other 3/8
  stage: 2
  left:
    lace: left
    p: 0.048570981503956424
    offset: [0.13464945031903913, 0.21921415009690015, 0.47486325031827104]
    dw: 0.016006899326386485
  right:
    lace: right
    p: 0.05932200810795414
    offset: [-0.10226894799522519, -0.239439457888253, 0.4584681062716564]
    dw: 0.0013716302957953027
- name: turn round each other 4/8
  stage: 2
  left:
    lace: left
    p: 0.03347027273327312
    offset: [-0.006000063412691342, 0.292941513123143, 0.4396495570561498]
    dw: -0.0030003443313111836
  right:
    lace: right
    p: 0.025149723737399373
    offset: [-0.018225080628518686, -0.2679004643453483, 0.453323176825627]
    dw: 0.012111557468996354
- name: turn round each other 5/8
  stage: 2
  left:
    lace: left
    p: 0.04185248618134381
    offset: [-0.13032651489665933, 0.24111869113055845, 0.4551776086037807]
    dw: 0.03191179180656873
  right:
    lace: right
    p: 0.055548962240092085
    offset: [0.10662860472076888, -0.24406329853011421, 0.4455896692526637]
    dw: 0.004298349624379484
- name: turn round each other 6/8
  stage: 2
  left:
    lace: left
    p: 0.025208030449996206
    offset: [-0.13598938818340234, 0.0920875627767545, 0.44435707337504987]
    dw: 0.010374040965293011
  right:
    lace: right
    p: 0.07457652395605892
    offset: [0.14998798296672844, -0.11110764791941999, 0.4303367232598294]
    dw: 0.015672845356673556
- name: turn round each other 7/8
  stage: 2
  left:
    lace: left
    p: 0.052688617306818335
    offset: [-0.10396922804151333, 0.01197246075090096, 0.4464648295730596]
    dw: 0.003346434135139334
  right:
    lace: right
    p: 0.03351112603772772
    offset: [0.12490787273945211, -0.006025130886657315, 0.4398430224171889]
    dw: -0.02127079565278782
- name: turn round each other 8/8
  stage: 2
  left:
    lace: left
    p: 0.07557529739354506
    offset: [0.008876680008743705, -0.08533570077059596, 0.4578453041882189]
    dw: -0.0047531782024928665
  right:
    lace: right
    p: 0.06551722462777645
    offset: [0.0030075606740762022, 0.04845621483533384, 0.4531168384572349]
    dw: 0.001161942112419467
- name: pull apart, the twist down to the shoe
  stage: 2
  left:
    lace: left
    p: 0.06990506568436283
    offset: [0.03345923934659441, -0.1620435308202118, 0.2483014094282073]
    dw: -0.004594243634000925
  right:
    lace: right
    p: 0.07218705933029428
    offset: [-0.00040429344112791936, 0.13982140792691275, 0.2585281252673939]
    dw: -0.004720200703768496
