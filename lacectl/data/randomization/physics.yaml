about: The physics alone, at default.yaml's ranges; the shoe and the camera exact.
friction: 0.3
link_mass: 0.3
joint_damping: 0.5
