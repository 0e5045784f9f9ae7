algorithm:
  learning_rate: 0.0006380556092044456
  batch_size: 1024
  tau: 0.001
  gamma: 0.95
  train_freq: 2
  gradient_steps: 2
  policy_kwargs:
    net_arch:
    - 256
    - 256
    features_extractor_kwargs:
      embed_dim: 64
  ent_coef: auto
