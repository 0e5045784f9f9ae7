# Deterministic actions from a Polyak-averaged copy of the actor (coefficient 0.001 per update,
# about the last 1000 updates): do the final models stop swinging? Measured before navigation's
# success bonus (off here); the navigation recipe otherwise
algorithm:
  train_freq: 1  # as measured: an update every VecEnv step (navigation's default then, 2 now)
  policy_kwargs:
    actor_averaging: 0.001
env_kwargs:
  success_bonus: 0.0
