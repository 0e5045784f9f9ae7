# Deterministic actions from a Polyak-averaged copy of the actor (coefficient 0.001 per update,
# about the last 1000 updates): do the final models stop swinging? The task's recipe otherwise
algorithm:
  policy_kwargs:
    actor_averaging: 0.001
