# Navigation with the 2-dim force action in [-1, 1]^2 (the paper's acceleration control), as line and
# polygon use, instead of MPE2's 5-dim action; the navigation recipe otherwise
env_kwargs:
  action: force
