# As measured: before navigation's success bonus and the averaged actor (both off here)
# The learning rate falling linearly from 1e-3 to 0 over the run (RL Zoo's lin_1e-3), against the
# constant 1e-3: do the policies stop swinging at the end? MPE2's action, as the runs it is
# compared with; the task's recipe otherwise
algorithm:
  train_freq: 1  # as measured: an update every VecEnv step (navigation's default then, 2 now)
  policy_kwargs:
    actor_averaging: null
  learning_rate: lin_1e-3
env_kwargs:
  success_bonus: 0.0
  action: mpe
