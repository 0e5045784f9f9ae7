algorithm:
  train_freq: 2
