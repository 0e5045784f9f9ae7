# The main job with twice the learning rate (2e-3): does an update learn more?
algorithm:
  learning_rate: 0.002
