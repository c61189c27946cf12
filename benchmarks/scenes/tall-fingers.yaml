about: >-
  The pinch scene's fingers made 6 cm tall (the built-in ones are 2 cm, the lace's diameter), tried in
  benchmarks/grasp.py as a remedy for pinched laces slipping out past the fingers' edge; it did not help (docs/scene-model.md,
  "Grasping a lace").
gripper:
  finger_size: [0.016, 0.075, 0.06]
  block_size: [0.016, 0.02, 0.06]
controller:
  finger_force_limit: 10.0
