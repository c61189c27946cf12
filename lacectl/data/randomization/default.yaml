about: >
  Every randomization at once: the physics, the shoe and the camera (the ranges of physics.yaml, shoe.yaml and
  perception.yaml). Relative ranges r scale a setting by a factor drawn uniformly in [1 - r, 1 + r].
friction: 0.3          # shoe, lace and finger friction, each its own factor: lace 0.35 to 0.65
link_mass: 0.3         # the lace's link mass: 14 to 26 g
joint_damping: 0.5     # the lace joints' damping: 0.0005 to 0.0015 N m s/rad
shoe_height: 0.01      # m: the shoe and its lace anchors 1 cm up or down against the grippers
shoe_radius: 0.15      # the shoe's radius 7.65 to 10.35 cm, its top where it was
anchor_spacing: 0.005  # m: each anchor 5.5 to 6.5 cm from the shoe's middle
keypoint_noise: 0.002  # m: the camera's error per keypoint and axis (standard deviation)
keypoint_drop: 0.1     # up to 10 % of the keypoints missing in each image (the episode's rate drawn in [0, 0.1])
