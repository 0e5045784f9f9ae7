# Navigation with 7 agents, an update every second VecEnv step (navigation's default at 3
# agents) on 256 agent rows; navigation7_long.yaml's 1.5M agent-steps otherwise
task: navigation
n_agents: 7
timesteps: 1500000
algorithm:
  train_freq: 2
