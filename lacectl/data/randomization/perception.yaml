about: The camera alone, at default.yaml's ranges; the physics and the shoe exact.
keypoint_noise: 0.002
keypoint_drop: 0.1
