# Navigation with 7 agents at half the learning rate (5e-4), on navigation7_long.yaml's 1.5M
# agent-steps and its update every VecEnv step
task: navigation
n_agents: 7
timesteps: 1500000
algorithm:
  train_freq: 1
  learning_rate: 0.0005
