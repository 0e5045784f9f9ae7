algorithm:
  learning_rate: 0.0016887265716227365
  batch_size: 256
  tau: 0.005
  gamma: 0.9
  train_freq: 4
  gradient_steps: 8
  policy_kwargs:
    net_arch:
    - 256
    - 256
  ent_coef: 0.05
