task: navigation
n_agents: 2
n_envs: 8
timesteps: 30000
seed: 0
eval_episodes: 20
eval_freq: 50000
env_kwargs: {}
algorithm:
  learning_rate: 0.0005529707804604394
  buffer_size: 1000000
  learning_starts: 1000
  batch_size: 256
  tau: 0.01
  gamma: 0.95
  train_freq: 1
  gradient_steps: 2
  ent_coef: 0.01
  policy_kwargs:
    net_arch:
    - 128
    - 128
    critic: central
    extractor: hgat
    features_extractor_kwargs:
      embed_dim: 128
      n_heads: 2
      hops: 3
