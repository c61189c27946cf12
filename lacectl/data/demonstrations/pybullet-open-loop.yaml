name: pybullet-open-loop
backend: pybullet
description: >
  The thesis's 12-move human demonstration, retuned for the PyBullet shoe.
  Per move and arm: [dx, dy, dz, dw] in metres, displacements of the commanded
  gripper position and width. Stage 1 (moves 0-3) lifts both laces: each
  gripper hooks its lace on a finger and lifts it over the shoe top. Our
  grippers start 4 cm further out than the original's (their fingers would
  touch the hanging laces otherwise), so move 1 reaches 3 cm further in
  (dy 0.075 instead of 0.045). Moves 4-11 are the original's, untuned. From
  the nominal condition they make no first throw (the laces' |Lk| is 0.675,
  the check needs 0.75); from the 100 benchmark conditions 7 runs tie, and 16
  of the 50 runs that lift both laces break a lace joint in stage 2
  (docs/results.md, "The first throw, judged for real").
moves:
  - {name: tilt up and align,          stage: 1, left: [0.05, 0, 0, 0],      right: [-0.05, 0, 0, 0]}
  - {name: go towards the shoe,        stage: 1, left: [0, 0.075, -0.04, 0], right: [0, -0.075, -0.04, 0]}
  - {name: push into the lace,         stage: 1, left: [-0.17, 0, 0, 0],     right: [0.17, 0, 0, 0]}
  - {name: lift the lace,              stage: 1, left: [0, 0, 0.2, 0],       right: [0, 0, 0.2, 0]}
  - {name: lift, align, come together, stage: 2, left: [0.2, 0.1, 0, 0.1],   right: [-0.1, 0, 0.1, 0]}
  - {name: come together,              stage: 2, left: [0, 0.1, 0, 0],       right: [0, -0.1, 0, 0]}
  - {name: close left gripper,         stage: 2, left: [0, 0, 0, -0.1],      right: [0, 0, 0, 0]}
  - {name: align for 2nd lace 1,       stage: 2, left: [0, -0.1, 0.05, 0],   right: [-0.05, 0, -0.05, 0]}
  - {name: align for 2nd lace 2,       stage: 2, left: [0, 0, 0.05, 0],      right: [0, -0.15, -0.1, 0.1]}
  - {name: close right gripper,        stage: 2, left: [0, 0, 0, 0],         right: [0, 0, 0, -0.1]}
  - {name: final pull 1,               stage: 2, left: [0, -0.1, -0.05, 0],  right: [0, 0.1, 0.1, 0]}
  - {name: final pull 2,               stage: 2, left: [-0.1, -0.2, -0.1, 0], right: [0, 0.3, -0.05, 0]}
