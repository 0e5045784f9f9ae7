# Deterministic actions from a Polyak-averaged copy of the actor (coefficient 0.001 per update,
# about the last 1000 updates): do the final models stop swinging? Measured before navigation's
# success bonus (off here); the navigation recipe otherwise
algorithm:
  policy_kwargs:
    actor_averaging: 0.001
env_kwargs:
  success_bonus: 0.0
