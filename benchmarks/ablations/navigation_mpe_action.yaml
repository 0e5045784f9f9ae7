# As measured: before navigation's success bonus and the averaged actor (both off here)
# Navigation with MPE2's own 5-dim action in [0, 1] (the default before the force action); the
# navigation recipe otherwise
env_kwargs:
  success_bonus: 0.0
  action: mpe
algorithm:
  train_freq: 1  # as measured: an update every VecEnv step (navigation's default then, 2 now)
  policy_kwargs:
    actor_averaging: null
