# MADDPG: the off-policy settings every method shares, Gaussian exploration noise.
default:
  learning_rate: 1.0e-3
  buffer_size: 1000000
  learning_starts: 1000
  batch_size: 256
  tau: 0.005
  gamma: 0.95
  train_freq: 1
  gradient_steps: 1
  exploration_noise: 0.1
  policy_kwargs:
    net_arch: [64, 64]
