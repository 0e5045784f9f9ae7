# A success bonus of 10 to every agent at the step every landmark is covered (sb3_hgat.envs.navigation):
# does it make the rule's last 0.1 reliable? Measured without the averaged actor (off here); the
# navigation recipe otherwise
algorithm:
  train_freq: 1  # as measured: an update every VecEnv step (navigation's default then, 2 now)
  policy_kwargs:
    actor_averaging: null
env_kwargs:
  success_bonus: 10.0
