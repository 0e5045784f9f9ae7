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
algo: sac
algorithm:
  learning_rate: 0.0016887265716227365
  buffer_size: 1000000
  learning_starts: 1000
  batch_size: 256
  tau: 0.005
  gamma: 0.9
  train_freq: 4
  gradient_steps: 8
  ent_coef: 0.05
  policy_kwargs:
    net_arch:
    - 256
    - 256
