controller:
  kd_rot: 0.6
backend:
  pybullet:
    numNonContactInnerIterations: 3
    timestep: 0.0016666666666666668
    numSolverIterations: 20
