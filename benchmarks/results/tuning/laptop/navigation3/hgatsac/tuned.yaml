algorithm:
  learning_rate: 0.0011372865354180189
  batch_size: 512
  tau: 0.01
  gamma: 0.95
  train_freq: 4
  gradient_steps: 4
  policy_kwargs:
    net_arch:
    - 256
    - 256
    features_extractor_kwargs:
      embed_dim: 128
      n_heads: 2
      hops: 2
  ent_coef: auto_0.1
