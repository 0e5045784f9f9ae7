task: navigation
n_agents: 3
n_envs: 8
timesteps: 150000
seed: 100
eval_episodes: 50
eval_freq: 50000
env_kwargs:
  action: force
  success_bonus: 10.0
save_replay_buffer: false
algo: dgn
algorithm:
  learning_rate: 0.0004395658643680051
  buffer_size: 1000000
  learning_starts: 1000
  batch_size: 1024
  tau: 0.01
  gamma: 0.95
  train_freq: 4
  gradient_steps: 8
  ent_coef: auto
  policy_kwargs:
    net_arch:
    - 128
    - 128
    features_extractor_kwargs:
      embed_dim: 64
      n_heads: 4
      hops: 2
      neighbours: 3
