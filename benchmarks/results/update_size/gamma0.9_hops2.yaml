# The main job with the nav3-hgatsac study's best trial's discount and hops (gamma 0.9, 2 hops
# against 0.95 and 3), at the recipe's update count and batch: cheaper updates, sooner learning?
algorithm:
  gamma: 0.9
  policy_kwargs:
    features_extractor_kwargs:
      hops: 2
