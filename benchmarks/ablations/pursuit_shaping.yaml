# Pursuit N = 4 with potential-based shaping of the sparse catch reward (shaping: 1.0, gamma 0.95 as
# HGATSAC's) and 1.2M agent-steps; MPE2's action, the pursuit recipe otherwise
task: pursuit
timesteps: 1200000
env_kwargs:
  shaping: 1.0
