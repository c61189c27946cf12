backend:
  pybullet:
    numNonContactInnerIterations: 3
    timestep: 0.00125
    numSolverIterations: 20
