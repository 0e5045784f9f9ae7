# The nav3-maac study's best trial (150k agent-steps) at the main job's budget and 100 evaluation games
task: navigation
n_agents: 3
n_envs: 8
timesteps: 450000
seed: 0
eval_episodes: 100
eval_freq: 50000
env_kwargs:
  action: force
  success_bonus: 10.0
save_replay_buffer: false
algo: maac
algorithm:
  learning_rate: 0.00018837776783783838
  buffer_size: 1000000
  learning_starts: 1000
  batch_size: 128
  tau: 0.01
  gamma: 0.9
  train_freq: 2
  gradient_steps: 4
  ent_coef: auto_0.1
  policy_kwargs:
    net_arch:
    - 64
    - 64
    features_extractor_kwargs:
      embed_dim: 128
