# Navigation with the coverage feature: each landmark's features gain its distance to its nearest
# agent (sb3_hgat.envs.navigation, coverage=True), which HGAT cannot compute from the entities one by one;
# the navigation recipe otherwise (the force action, the success bonus, the averaged actor).
# For curricula over team sizes: sb3-hgat curriculum --hyperparams this file --stages 3,7,11,15.
task: navigation
env_kwargs:
  coverage: true
