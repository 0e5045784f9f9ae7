# The paper's communicating actor: 3 rounds of messages among teammates, measured with MPE2's
# action (the navigation default then); the task's defaults otherwise
algorithm:
  policy_kwargs:
    communication_hops: 3
    communication_heads: 2
env_kwargs:
  action: mpe
