# What every run starts from, before its algorithm's file and its task's recipe: the main job
# (`sb3-hgat train`), navigation with 3 agents, sized for a 2-core CPU. Every key a settings file
# (--hyperparams) may hold is here, plus `algorithm`, the algorithm's keyword arguments.
task: navigation
n_agents: 3
n_envs: 8
timesteps: 450000
seed: 0
eval_episodes: 100
eval_freq: 50000
env_kwargs: {}
save_replay_buffer: false  # checkpoints keep the replay buffer too, so a resumed run has it
algo: hgatsac
