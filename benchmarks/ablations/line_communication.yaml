# The paper's communicating actor on line N = 5: 3 rounds of messages among teammates, against
# the line recipe's runs (benchmarks.main_job, seeds 0-2), which were trained without an averaged
# actor: off here too, so the two differ by the messages only
algorithm:
  train_freq: 1  # as measured: an update every VecEnv step (line's default then, 2 now)
  policy_kwargs:
    actor_averaging: null
    communication_hops: 3
    communication_heads: 2
