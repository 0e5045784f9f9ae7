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
algo: ppo
algorithm:
  learning_rate: 0.001002806668544501
  n_steps: 256
  batch_size: 512
  n_epochs: 10
  gamma: 0.95
  gae_lambda: 0.9
  ent_coef: 0.01
  policy_kwargs:
    net_arch:
    - 128
    - 128
