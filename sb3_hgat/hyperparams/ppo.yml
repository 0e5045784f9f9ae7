# SB3's PPO, one MLP policy shared by every agent slot.
default:
  learning_rate: 3.0e-4
  n_steps: 128
  batch_size: 256
  n_epochs: 10
  gamma: 0.95
  gae_lambda: 0.95
  ent_coef: 0.0
  policy_kwargs:
    net_arch: [64, 64]
