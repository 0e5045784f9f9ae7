# Navigation with 7 agents on a budget of its own: the force action (it learned line and polygon)
# and 1.5M agent-steps; the navigation recipe otherwise
task: navigation
n_agents: 7
timesteps: 1500000
env_kwargs:
  action: force
