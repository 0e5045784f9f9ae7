algorithm:
  learning_rate: 0.0004395658643680051
  batch_size: 1024
  tau: 0.01
  gamma: 0.95
  train_freq: 4
  gradient_steps: 8
  policy_kwargs:
    net_arch:
    - 128
    - 128
    features_extractor_kwargs:
      embed_dim: 64
      n_heads: 4
      hops: 2
  ent_coef: auto
