"""The paper's MPE tasks as entity graphs: navigation, line, polygon and pursuit.

Installed as ``sb3_hgat.envs``; import it under that name only (one copy of every class)."""

if __name__ != "sb3_hgat.envs":
    raise ImportError(f"import the tasks as sb3_hgat.envs, not as {__name__!r} (pip install -e . from the checkout)")

from sb3_hgat.envs.tasks import TASKS, make_env, make_vec_env  # noqa: E402
from sb3_hgat.mpe import MPEGraphEnv  # noqa: E402

__all__ = ["TASKS", "MPEGraphEnv", "make_env", "make_vec_env"]
