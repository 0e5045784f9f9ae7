# Pursuit with 4 pursuers on 2M agent-steps, now the pursuit recipe itself: at 1.2M seed 2 was
# still climbing (S% 50 -> 69 -> 76 over its last evaluations) and the mean (88.3) under the chase
# heuristic's 91 on the evaluation games. Kept as the file its runs (main_job_pursuit4_2m) were made with.
task: pursuit
timesteps: 2000000
