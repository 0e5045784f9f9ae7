# The main job with three times the learning rate (3e-3)
algorithm:
  learning_rate: 0.003
