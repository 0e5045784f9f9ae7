# As measured: before navigation's success bonus and the averaged actor (both off here)
# The paper's communicating actor: 3 rounds of messages among teammates, measured with MPE2's
# action (the navigation default then); the task's defaults otherwise
algorithm:
  train_freq: 1  # as measured: an update every VecEnv step (navigation's default then, 2 now)
  policy_kwargs:
    actor_averaging: null
    communication_hops: 3
    communication_heads: 2
env_kwargs:
  success_bonus: 0.0
  action: mpe
