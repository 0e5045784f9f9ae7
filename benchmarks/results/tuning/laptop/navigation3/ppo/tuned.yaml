algorithm:
  learning_rate: 0.001002806668544501
  n_steps: 256
  batch_size: 512
  gamma: 0.95
  gae_lambda: 0.9
  ent_coef: 0.01
  policy_kwargs:
    net_arch:
    - 128
    - 128
