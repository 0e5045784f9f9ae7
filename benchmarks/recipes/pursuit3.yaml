# Pursuit with 3 pursuers (the size the issue keeps beside the paper's 4) on 1.2M agent-steps,
# the pursuit recipe otherwise (its runs were made when 1.2M was pursuit's default)
task: pursuit
n_agents: 3
timesteps: 1200000
