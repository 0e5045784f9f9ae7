# Navigation with 7 agents (the paper's Table 2, second column), measured with MPE2's action (the
# navigation default then), before navigation's success bonus and the averaged actor (both off
# here); the navigation recipe otherwise
task: navigation
n_agents: 7
algorithm:
  train_freq: 1  # as measured: an update every VecEnv step (navigation's default then, 2 now)
  policy_kwargs:
    actor_averaging: null
env_kwargs:
  action: mpe
  success_bonus: 0.0
