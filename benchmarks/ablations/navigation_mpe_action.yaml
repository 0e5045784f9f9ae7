# Navigation with MPE2's own 5-dim action in [0, 1] (the default before the force action); the
# navigation recipe otherwise
env_kwargs:
  action: mpe
