# Navigation with 7 agents on batches of 512 agent rows (73 teams instead of 36), on
# navigation7_long.yaml's 1.5M agent-steps and its update every VecEnv step
task: navigation
n_agents: 7
timesteps: 1500000
algorithm:
  train_freq: 1
  batch_size: 512
