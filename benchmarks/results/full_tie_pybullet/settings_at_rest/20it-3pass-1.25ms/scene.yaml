sim:
  timestep: 0.00125
  solver_iterations: 20
backend:
  pybullet:
    numNonContactInnerIterations: 3
