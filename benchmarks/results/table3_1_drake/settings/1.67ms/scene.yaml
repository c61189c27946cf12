backend:
  drake:
    timestep: 0.0016666666666666668
