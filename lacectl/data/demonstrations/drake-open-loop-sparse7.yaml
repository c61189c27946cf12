name: drake-open-loop-sparse7
backend: drake
description: >
  Stage 1 of drake-open-loop as 7 sparse moves (the thesis's AIS chapter,
  T = 7): the push is split in two and the lift in three. Same path, more
  decision points; a data change only.
moves:
  - {name: tilt up and align,   stage: 1, left: [0.05, 0, 0, 0],      right: [-0.05, 0, 0, 0]}
  - {name: go towards the shoe, stage: 1, left: [0, 0.075, -0.04, 0], right: [0, -0.075, -0.04, 0]}
  - {name: push into the lace 1, stage: 1, left: [-0.085, 0, 0, 0],   right: [0.085, 0, 0, 0]}
  - {name: push into the lace 2, stage: 1, left: [-0.085, 0, 0, 0],   right: [0.085, 0, 0, 0]}
  - {name: lift the lace 1,     stage: 1, left: [0, 0, 0.07, 0],      right: [0, 0, 0.07, 0]}
  - {name: lift the lace 2,     stage: 1, left: [0, 0, 0.07, 0],      right: [0, 0, 0.07, 0]}
  - {name: lift the lace 3,     stage: 1, left: [0, 0, 0.06, 0],      right: [0, 0, 0.06, 0]}
