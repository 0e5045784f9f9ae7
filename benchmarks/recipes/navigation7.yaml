# Navigation with 7 agents (the paper's Table 2, second column), measured with MPE2's action (the
# navigation default then); the navigation recipe otherwise
task: navigation
n_agents: 7
env_kwargs:
  action: mpe
