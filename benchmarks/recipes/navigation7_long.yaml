# Navigation with 7 agents on a budget of its own: 1.5M agent-steps; the navigation recipe
# otherwise (the force action, the success bonus, the averaged actor)
task: navigation
n_agents: 7
timesteps: 1500000
algorithm:
  train_freq: 1  # as measured: an update every VecEnv step (navigation's default then, 2 now)
