# Navigation with the 2-dim force action in [-1, 1]^2 (the paper's acceleration control): the
# navigation recipe's own action since these runs; kept so that the runs made with it reproduce
env_kwargs:
  action: force
