# Half the updates on line's shared 2M agent-steps (line's default from early to 19 December 2026)
timesteps: 2000000
algorithm:
  train_freq: 2
