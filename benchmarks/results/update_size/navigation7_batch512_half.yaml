# Navigation with 7 agents on batches of 512 agent rows (73 teams), an update every second
# VecEnv step: about the update work per agent-step of navigation7_long.yaml (256 rows every
# step), spent on half as many, larger batches; its 1.5M agent-steps
task: navigation
n_agents: 7
timesteps: 1500000
algorithm:
  train_freq: 2
  batch_size: 512
