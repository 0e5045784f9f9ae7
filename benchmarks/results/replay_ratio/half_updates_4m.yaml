# Half the updates on twice line's 2M agent-steps: about the minutes of every step on 2M
timesteps: 4000000
algorithm:
  train_freq: 2
