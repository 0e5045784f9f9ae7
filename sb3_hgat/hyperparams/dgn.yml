# DGN: the SAC settings every SAC-based method shares; two relation kernels (hops) over the 3
# nearest teammates, at the HGAT's size.
default:
  learning_rate: 1.0e-3
  buffer_size: 1000000
  learning_starts: 1000
  batch_size: 256
  tau: 0.005
  gamma: 0.95
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs:
    net_arch: [64, 64]
    features_extractor_kwargs: {embed_dim: 64, n_heads: 2, hops: 2, neighbours: 3}
