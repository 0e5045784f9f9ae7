# Navigation with 7 agents on navigation7_3m.yaml's 3M agent-steps with an update every second
# VecEnv step: about the minutes of navigation7_long.yaml's 1.5M with an update every step
task: navigation
n_agents: 7
timesteps: 3000000
algorithm:
  train_freq: 2
