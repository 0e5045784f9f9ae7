"""The paper's MPE tasks as entity graphs: navigation, line, polygon and pursuit."""

from envs.tasks import TASKS, make_env, make_vec_env
from sb3_hgat.mpe import MPEGraphEnv

__all__ = ["TASKS", "MPEGraphEnv", "make_env", "make_vec_env"]
