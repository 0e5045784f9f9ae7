# Navigation with 7 agents on twice the long budget: 3M agent-steps (about 50 min a run here);
# the navigation recipe otherwise (the force action, the success bonus, the averaged actor).
# At 1.5M (navigation7_long.yaml) S% was still climbing: 22 and 42 at the last evaluations.
task: navigation
n_agents: 7
timesteps: 3000000
algorithm:
  train_freq: 1  # as measured: an update every VecEnv step (navigation's default then, 2 now)
