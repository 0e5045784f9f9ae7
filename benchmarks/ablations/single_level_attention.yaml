# HGATSAC without the hierarchy (the paper's claim, its section 4.2): one level of graph attention
# over every entity of every group, instead of attention within each group and then across the
# groups; the same sizes (64-dim, 2 heads, 3 hops), the shared encoder trained by the critic's
# loss, the navigation recipe otherwise.
algorithm:
  train_freq: 1  # as measured: an update every VecEnv step (navigation's default then, 2 now)
  policy_kwargs:
    extractor: gat
