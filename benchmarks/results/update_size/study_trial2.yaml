# The nav3-hgatsac study's trial 2 (88 % at 150k agent-steps in 4.8 min beside another trial) on
# seeds 0-2 and 200k agent-steps: is it ahead of the recipe per minute, not only per agent-step?
timesteps: 200000
algorithm:
  learning_rate: 0.0010519289093896137
  batch_size: 512
  tau: 0.005
  gamma: 0.9
  train_freq: 2
  gradient_steps: 2
  ent_coef: auto
  policy_kwargs:
    net_arch: [64, 64]
    features_extractor_kwargs:
      embed_dim: 64
      n_heads: 2
      hops: 2
