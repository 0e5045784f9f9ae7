# Navigation with 7 agents on 1.5M agent-steps, before navigation's success bonus and the averaged
# actor (both off here): the force action, the navigation recipe otherwise
task: navigation
n_agents: 7
timesteps: 1500000
algorithm:
  policy_kwargs:
    actor_averaging: null
env_kwargs:
  action: force
  success_bonus: 0.0
