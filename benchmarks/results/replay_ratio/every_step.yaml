# An update every VecEnv step: the recipes before navigation, line and polygon took half the updates
algorithm:
  train_freq: 1
