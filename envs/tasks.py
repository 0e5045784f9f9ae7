"""The paper's four tasks by name (registered in :mod:`sb3_hgat.registry`) and the one call that
makes an SB3 VecEnv of any of them, or of a task you register yourself."""

from sb3_hgat.registry import TASKS, TaskSpec, make_env, make_vec_env, register, task_spec

get_task = task_spec

__all__ = ["TASKS", "TaskSpec", "get_task", "make_env", "make_vec_env", "register"]
