# As measured: before the averaged actor (off here)
# Pursuit N = 4 without the success bonus: the recipe before (shaping c = 10, MPE2's action, 1.2M
# agent-steps). The learners caught one prey and kept touching it (+10 a touch; 5.7 touches of
# caught prey an episode, both prey caught in 26 % of 100 episodes, seed 1): success ends the
# episode and that income with it
task: pursuit
timesteps: 1200000  # pursuit's default then
env_kwargs:
  success_bonus: 0.0
algorithm:
  policy_kwargs:
    actor_averaging: null
