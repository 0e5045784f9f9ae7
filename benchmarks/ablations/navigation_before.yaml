# Navigation's recipe before the success bonus and the averaged actor: the force action alone
# (the main job's runs of seeds 0-2 then)
algorithm:
  policy_kwargs:
    actor_averaging: null
env_kwargs:
  action: force
  success_bonus: 0.0
