# A success bonus of 10 to every agent at the step every landmark is covered (envs.navigation):
# does it make the rule's last 0.1 reliable? Measured without the averaged actor (off here); the
# navigation recipe otherwise
algorithm:
  policy_kwargs:
    actor_averaging: null
env_kwargs:
  success_bonus: 10.0
