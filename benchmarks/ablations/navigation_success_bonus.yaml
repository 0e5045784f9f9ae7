# A success bonus of 10 to every agent at the step every landmark is covered (envs.navigation):
# does it make the rule's last 0.1 reliable? The task's recipe otherwise
env_kwargs:
  success_bonus: 10.0
