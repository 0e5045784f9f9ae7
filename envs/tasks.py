"""The paper's four tasks by name, and the one call that makes an SB3 VecEnv of any of them."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from envs.formation import LineEnv, PolygonEnv
from envs.navigation import NavigationEnv
from envs.pursuit import PursuitEnv
from sb3_hgat.mpe import MPEGraphEnv
from sb3_hgat.vec_env import MultiAgentVecEnv

MAX_AGENTS = 20


@dataclass(frozen=True)
class Task:
    """A task: its env class, the team sizes it takes (the default is the paper's), and the agents
    the policy controls."""

    name: str
    env_class: type[MPEGraphEnv]
    min_agents: int
    default_agents: int
    controlled: Callable[[str], bool] | None = None


TASKS: dict[str, Task] = {
    "navigation": Task("navigation", NavigationEnv, 2, 3),
    "line": Task("line", LineEnv, 2, 5),
    "polygon": Task("polygon", PolygonEnv, 3, 4),
    "pursuit": Task("pursuit", PursuitEnv, 2, 4, controlled=lambda name: name.startswith("adversary")),
}


def get_task(name: str) -> Task:
    if name not in TASKS:
        raise ValueError(f"task {name!r} is unknown; known tasks: {', '.join(TASKS)}")
    return TASKS[name]


def make_env(task: str, n_agents: int | None = None, **kwargs: Any) -> MPEGraphEnv:
    """One game of ``task`` as a PettingZoo parallel env with graph observations.

    ``kwargs`` go to the task's env: ``max_cycles`` (25), ``render_mode``, the observation options
    ``radius``, ``nearest_k``, ``max_entities`` and task options such as pursuit's ``prey_speed``.
    """
    spec = get_task(task)
    n_agents = spec.default_agents if n_agents is None else n_agents
    if not isinstance(n_agents, int) or not spec.min_agents <= n_agents <= MAX_AGENTS:
        raise ValueError(
            f"n_agents={n_agents!r} is out of range for task {task!r}: it takes "
            f"{spec.min_agents} to {MAX_AGENTS} agents"
        )
    return spec.env_class(n_agents, **kwargs)


def make_vec_env(
    task: str,
    n_agents: int | None = None,
    n_envs: int = 8,
    seed: int | None = None,
    opponent: Any = None,
    **kwargs: Any,
) -> MultiAgentVecEnv:
    """``n_envs`` games of ``task`` as one SB3 VecEnv with a slot per controlled agent.

    ``seed`` seeds the first reset (game g gets ``seed + g``); ``opponent`` drives the agents the
    policy does not control (pursuit's prey; scripted by default). ``kwargs`` go to :func:`make_env`.
    """
    spec = get_task(task)
    venv = MultiAgentVecEnv(
        lambda: make_env(task, n_agents, **kwargs), n_envs=n_envs, controlled=spec.controlled, opponent=opponent
    )
    venv.task = task
    if seed is not None:
        venv.seed(seed)
    return venv
