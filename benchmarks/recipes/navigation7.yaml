# Navigation with 7 agents (the paper's Table 2, second column): the navigation recipe otherwise
task: navigation
n_agents: 7
