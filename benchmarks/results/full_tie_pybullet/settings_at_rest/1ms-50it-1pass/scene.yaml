backend:
  pybullet:
    timestep: 0.001
    numSolverIterations: 50
    numNonContactInnerIterations: 1
