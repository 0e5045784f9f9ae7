# Pursuit with 3 pursuers (the size the issue keeps beside the paper's 4): the pursuit recipe
task: pursuit
n_agents: 3
