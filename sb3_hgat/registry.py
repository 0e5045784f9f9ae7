"""Team tasks by name, in Gymnasium's entry-point style: the library resolves a task's string at
call time and never imports the tasks' modules, so anyone can add a task without editing ours::

    from sb3_hgat.registry import register, make_vec_env
    register("my_task", entry_point="my_package.my_task:MyTeamEnv", default_agents=4)
    env = make_vec_env("my_task", n_agents=6, n_envs=8, seed=0)

An entry point (a ``"module:attribute"`` string or the object itself) builds one game: a callable
``(n_agents, **kwargs) -> ParallelEnv`` whose observation spaces are each a ``GraphBox``
(an :class:`sb3_hgat.mpe.MPEGraphEnv` subclass, say).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from pettingzoo import ParallelEnv

from sb3_hgat.vec_env import MultiAgentVecEnv

EntryPoint = str | Callable[..., Any]


def load_entry_point(entry_point: EntryPoint) -> Any:
    """The object a ``"module:attribute"`` string names (an object passes through)."""
    if not isinstance(entry_point, str):
        return entry_point
    module, _, attribute = entry_point.partition(":")
    if not attribute:
        raise ValueError(f"entry point {entry_point!r} must be 'module:attribute', like 'my_package.tasks:MyEnv'")
    return getattr(importlib.import_module(module), attribute)


def every_agent(name: str) -> bool:
    return True


@dataclass(frozen=True)
class TaskSpec:
    """A task: how to build a game, the team sizes it takes (``default_agents``: the paper's), the
    agents the policy controls (``controlled``, a predicate on agent names; None: all of them) and
    ``check_settings``, a hook ``(run settings) -> None`` that raises ``ValueError`` for settings the
    task cannot learn with (pursuit's shaping needs the learner's discount)."""

    name: str
    entry_point: EntryPoint
    default_agents: int
    min_agents: int = 1
    max_agents: int = 20
    controlled: EntryPoint | None = None
    check_settings: EntryPoint | None = None

    def __post_init__(self) -> None:
        if not self.min_agents <= self.default_agents <= self.max_agents:
            raise ValueError(
                f"task {self.name!r}: default_agents={self.default_agents} must lie in "
                f"[min_agents={self.min_agents}, max_agents={self.max_agents}]"
            )

    def is_controlled(self) -> Callable[[str], bool]:
        return every_agent if self.controlled is None else load_entry_point(self.controlled)

    def check(self, settings: dict[str, Any]) -> None:
        if self.check_settings is not None:
            load_entry_point(self.check_settings)(settings)

    def make_env(self, n_agents: int | None = None, **kwargs: Any) -> ParallelEnv:
        n_agents = self.default_agents if n_agents is None else n_agents
        if not isinstance(n_agents, int) or not self.min_agents <= n_agents <= self.max_agents:
            raise ValueError(
                f"n_agents={n_agents!r} is out of range for task {self.name!r}: it takes "
                f"{self.min_agents} to {self.max_agents} agents"
            )
        return load_entry_point(self.entry_point)(n_agents, **kwargs)


TASKS: dict[str, TaskSpec] = {}


def register(name: str, entry_point: EntryPoint, **spec: Any) -> TaskSpec:
    """Register (or replace) a task under ``name``; ``spec`` takes :class:`TaskSpec`'s fields."""
    TASKS[name] = TaskSpec(name, entry_point, **spec)
    return TASKS[name]


def task_spec(name: str) -> TaskSpec:
    if name not in TASKS:
        raise ValueError(f"task {name!r} is unknown; known tasks: {', '.join(TASKS)}")
    return TASKS[name]


def make_env(task: str, n_agents: int | None = None, **kwargs: Any) -> ParallelEnv:
    """One game of ``task`` as a PettingZoo parallel env with graph observations.

    ``kwargs`` go to the task's env: for the paper's tasks ``max_cycles`` (25), ``render_mode``,
    the observation options ``radius``, ``nearest_k``, ``max_entities`` and task options such as
    pursuit's ``prey_speed``."""
    return task_spec(task).make_env(n_agents, **kwargs)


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
    spec = task_spec(task)
    venv = MultiAgentVecEnv(
        lambda: spec.make_env(n_agents, **kwargs), n_envs=n_envs, controlled=spec.is_controlled(), opponent=opponent
    )
    venv.task = task
    if seed is not None:
        venv.seed(seed)
    return venv


# the paper's four tasks (sb3_hgat.envs)
register("navigation", "sb3_hgat.envs.navigation:NavigationEnv", min_agents=2, default_agents=3)
register("line", "sb3_hgat.envs.formation:LineEnv", min_agents=2, default_agents=5)
register("polygon", "sb3_hgat.envs.formation:PolygonEnv", min_agents=3, default_agents=4)
register(
    "pursuit",
    "sb3_hgat.envs.pursuit:PursuitEnv",
    min_agents=2,
    default_agents=4,
    controlled="sb3_hgat.envs.pursuit:is_pursuer",
    check_settings="sb3_hgat.envs.pursuit:check_settings",
)
