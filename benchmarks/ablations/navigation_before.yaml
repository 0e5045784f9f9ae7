# Navigation's recipe before the success bonus and the averaged actor: the force action alone
# (the main job's runs of seeds 0-2 then)
algorithm:
  train_freq: 1  # as measured: an update every VecEnv step (navigation's default then, 2 now)
  policy_kwargs:
    actor_averaging: null
env_kwargs:
  action: force
  success_bonus: 0.0
