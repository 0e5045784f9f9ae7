# Pursuit N = 4 with a success bonus of 100 to every pursuer at the step the last prey is caught,
# on top of the recipe (shaping c = 10, MPE2's action, 1.2M agent-steps). Under the recipe the
# learners caught one prey and kept touching it (+10 a touch; 5.7 touches of caught prey an
# episode, both prey caught in 26 % of 100 episodes, seed 1): success ends the episode and that
# income with it
task: pursuit
env_kwargs:
  shaping: 10.0
  success_bonus: 100.0
