# Pursuit N = 4 with potential-based shaping of the catch reward: c = 10 (gamma 0.95, HGATSAC's),
# 1.2M agent-steps; MPE2's action, the pursuit recipe otherwise. Without it the learners stand
# still: the chase heuristic's return under the paper's reward is negative (about +37 from
# touching prey, -49 from touching obstacles per episode), and c = 1 was too weak to change that
task: pursuit
timesteps: 1200000
env_kwargs:
  shaping: 10.0
