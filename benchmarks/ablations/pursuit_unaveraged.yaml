# Pursuit N = 4 with deterministic actions from the trained actor, not its average: the recipe
# before the averaged actor (the same training runs: averaging leaves them as they are)
task: pursuit
timesteps: 1200000  # pursuit's default then
algorithm:
  policy_kwargs:
    actor_averaging: null
