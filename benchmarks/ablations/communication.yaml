# The paper's communicating actor: 3 rounds of messages among teammates (the rest: the task's defaults)
algorithm:
  policy_kwargs:
    communication_hops: 3
    communication_heads: 2
