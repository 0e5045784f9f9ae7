# Line's recipe before 20 December 2026, the one every method shares: 2M agent-steps, an update every VecEnv step
timesteps: 2000000
algorithm:
  train_freq: 1
