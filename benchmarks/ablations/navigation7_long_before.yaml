# Navigation with 7 agents on 1.5M agent-steps, before navigation's success bonus and the averaged
# actor (both off here): the force action, the navigation recipe otherwise
task: navigation
n_agents: 7
timesteps: 1500000
algorithm:
  train_freq: 1  # as measured: an update every VecEnv step (navigation's default then, 2 now)
  policy_kwargs:
    actor_averaging: null
env_kwargs:
  action: force
  success_bonus: 0.0
