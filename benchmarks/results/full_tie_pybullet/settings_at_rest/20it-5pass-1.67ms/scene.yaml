sim:
  timestep: 0.0016666666666666668
  solver_iterations: 20
controller:
  kd_rot: 0.6
backend:
  pybullet:
    numNonContactInnerIterations: 5
