# The main job with a shorter horizon (gamma 0.9 against 0.95), as in the nav3-hgatsac study's
# best trial (88 % at 150k agent-steps): does the discount, not that trial's extra updates, learn sooner?
algorithm:
  gamma: 0.9
