# The main job with twice the target networks' rate (tau 0.01): do targets lag the learning?
algorithm:
  tau: 0.01
