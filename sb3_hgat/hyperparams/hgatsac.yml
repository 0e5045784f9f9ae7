# HGATSAC (MAHGAC). `default`: its keyword arguments on every task, the SAC settings every SAC-based
# method shares, with a 64-dim HGAT (the paper's structure at CPU sizes). A task's section is
# HGATSAC's own recipe there, applied at the task's own team size only and never in the
# comparison's tables (benchmarks.paper gives every method `default`); the measurements that chose
# it: benchmarks/results/replay_ratio.md and update_size.md.
default:
  learning_rate: 1.0e-3
  buffer_size: 1000000
  learning_starts: 1000
  batch_size: 256
  tau: 0.005
  gamma: 0.95
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs:
    net_arch: [64, 64]
    critic: central
    extractor: hgat
    features_extractor_kwargs: {embed_dim: 64, n_heads: 2, hops: 3}
navigation:
  algorithm: {train_freq: 2}
line:
  timesteps: 4000000
  algorithm: {train_freq: 2}
polygon:
  algorithm: {train_freq: 2}
