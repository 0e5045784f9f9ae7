"""The paper's MPE tasks as entity graphs: navigation, line, polygon and pursuit."""

from envs.mpe_env import MPEGraphEnv
from envs.tasks import TASKS, make_env, make_vec_env

__all__ = ["TASKS", "MPEGraphEnv", "make_env", "make_vec_env"]
