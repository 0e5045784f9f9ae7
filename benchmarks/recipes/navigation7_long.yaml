# Navigation with 7 agents on a budget of its own: 1.5M agent-steps; the navigation recipe
# otherwise (the force action, the success bonus, the averaged actor)
task: navigation
n_agents: 7
timesteps: 1500000
