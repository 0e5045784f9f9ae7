# Navigation with 7 agents at a learning rate of 2e-3, on navigation7_long.yaml's 1.5M agent-steps
# and its update every VecEnv step, so that its curves compare with those runs' (and the 3M runs')
task: navigation
n_agents: 7
timesteps: 1500000
algorithm:
  train_freq: 1
  learning_rate: 0.002
