# Each task's recipe, the same for every method (the paper's "identical experimental settings"):
# the budget at the task's paper team size and the task's options. Why each option, with the runs
# that chose it: benchmarks/results/tasks.md and benchmarks/results/ablations.md.
navigation:
  env_kwargs: {action: force, success_bonus: 10.0}
line:
  timesteps: 2000000
  env_kwargs: {action: force}
polygon:
  timesteps: 1200000
  env_kwargs: {action: force}
pursuit:
  timesteps: 2000000
  env_kwargs: {shaping: 10.0, success_bonus: 100.0}
