# The main job with both: learning rate 2e-3 and tau 0.01
algorithm:
  learning_rate: 0.002
  tau: 0.01
