about: The shoe alone, at default.yaml's ranges; the physics and the camera exact.
shoe_height: 0.01
shoe_radius: 0.15
anchor_spacing: 0.005
