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
algo: hgatsac
algorithm:
  learning_rate: 0.0011372865354180189
  buffer_size: 1000000
  learning_starts: 1000
  batch_size: 512
  tau: 0.01
  gamma: 0.95
  train_freq: 4
  gradient_steps: 4
  ent_coef: auto_0.1
  policy_kwargs:
    net_arch:
    - 256
    - 256
    critic: central
    extractor: hgat
    features_extractor_kwargs:
      embed_dim: 128
      n_heads: 2
      hops: 2
