"""A run's settings: the recipe files' defaults for a task, algorithm and team size, a
settings file on top, and what they build (the algorithm's class and keyword arguments, the envs).

A run's settings are one dictionary, the shape of a ``hyperparams.yaml``: the task and team, the
budget, evaluation, the algorithm (``algo``) and its section of keyword arguments. They resolve
from the recipe files (:mod:`sb3_hgat.recipes`), then a YAML file, then the command line. Every
run writes what it used, so that ``--hyperparams FILE`` reproduces it.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

from stable_baselines3 import PPO, SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.utils import LinearSchedule

from sb3_hgat import recipes
from sb3_hgat.baselines import DGN, MAAC, G2ANet
from sb3_hgat.extractors import FlatExtractor, GraphAttentionExtractor, HGATExtractor
from sb3_hgat.hgat_sac import HGATSAC
from sb3_hgat.maddpg import MADDPG
from sb3_hgat.recipes import (
    DEFAULTS,
    ConfigError,
    check_keys,
    deep_update,
    read_settings,
)
from sb3_hgat.registry import make_vec_env, task_spec

EVAL_SEED = 10_000  # evaluation games are seeded apart from training games


VALIDATION_SEED = 20_000  # games for choosing among checkpoints, apart from both


def algorithm_class(algo: str) -> type[BaseAlgorithm]:
    """The class ``algo`` names: sb3-hgat's team algorithms, or SB3's SAC and PPO with one policy
    shared by every agent slot of the team VecEnv."""
    classes: dict[str, type[BaseAlgorithm]] = {
        "hgatsac": HGATSAC,
        "maddpg": MADDPG,
        "maac": MAAC,
        "dgn": DGN,
        "g2anet": G2ANet,
        "sac": SAC,
        "ppo": PPO,
    }
    if algo not in classes:
        raise ConfigError(f"algo {algo!r} is unknown; known: {', '.join(classes)}")
    return classes[algo]


def extractor_classes() -> dict[str, type]:
    return {"hgat": HGATExtractor, "gat": GraphAttentionExtractor, "flat": FlatExtractor}


def task_defaults(
    task: str, algo: str = "hgatsac", shared: bool = False, n_agents: int | None = None
) -> dict[str, Any]:
    """The recipe files' settings of ``algo`` on ``task`` (:func:`sb3_hgat.recipes.task_defaults`),
    with the task's own team size from the registry."""
    try:
        own_agents = task_spec(task).default_agents
    except ValueError as error:
        raise ConfigError(str(error)) from error
    algorithm_class(algo)  # a clear error for an unknown one
    return recipes.task_defaults(task, algo, shared, n_agents, own_agents)


def scale_to_team(agent_rows: int, from_agents: int, to_agents: int) -> int:
    """A number of agent rows for a team of ``from_agents`` scaled to ``to_agents`` at the same
    number of teams: a budget at the same number of episodes (Table 3's and the laptop grid's rule),
    a batch at the same number of whole teams (the curriculum's)."""
    return agent_rows * to_agents // from_agents


def budget_warning(config: dict[str, Any]) -> str | None:
    """Why ``config``'s budget may be too small, or None: it is the budget the task's recipe gives its
    own team size, for a larger team. The way out it names first is a curriculum from the recipe's
    team (what that gives: benchmarks/results/curriculum_*.md)."""
    recipe = task_defaults(config["task"], config["algo"], n_agents=config["n_agents"])
    if config["n_agents"] <= recipe["n_agents"] or config["timesteps"] != recipe["timesteps"]:
        return None
    return (
        f"{config['timesteps']} agent-steps is {config['task']}'s recipe for {recipe['n_agents']} agents; "
        f"{config['n_agents']} agents need more: a curriculum from {recipe['n_agents']} "
        f"(sb3-hgat curriculum --task {config['task']} --stages {recipe['n_agents']},{config['n_agents']}; "
        "see benchmarks/results/curriculum_*.md in the source repository), or a larger --timesteps"
    )


def load_hyperparams(
    path: str | None,
    task: str | None = None,
    algo: str | None = None,
    n_agents: int | None = None,
    shared: bool = False,
) -> dict[str, Any]:
    """The defaults of the task, algorithm and team size (``shared``: without HGATSAC's own, as
    ``task_defaults``), updated by a YAML file (a run's hyperparams.yaml or tune's best.yaml).
    Task, algorithm and team size: the arguments' (the command line's), else the file's, else
    DEFAULTS' (the task's team)."""
    data: dict[str, Any] = {}
    if path is not None:
        file = Path(path)
        if not file.is_file():
            raise ConfigError(f"hyper-parameter file {path} does not exist")
        data = read_settings(file)
        check_keys(data, path)
    task = task or data.get("task") or DEFAULTS["task"]
    algo = algo or data.get("algo") or DEFAULTS["algo"]
    config = deep_update(task_defaults(task, algo, shared, n_agents or data.get("n_agents")), data)
    return dict(config, task=task, algo=algo, n_agents=n_agents or config["n_agents"])


def algorithm_kwargs(config: dict[str, Any]) -> dict[str, Any]:
    """The config's ``algorithm`` section as keyword arguments of its algorithm's class."""
    kwargs = copy.deepcopy(config["algorithm"])
    policy_kwargs = kwargs.pop("policy_kwargs", {})
    extractor = policy_kwargs.pop("extractor", None)
    if extractor is not None:
        classes = extractor_classes()
        if extractor not in classes:
            raise ConfigError(f"extractor {extractor!r} is unknown; known: {', '.join(classes)}")
        policy_kwargs["features_extractor_class"] = classes[extractor]
    kwargs["policy_kwargs"] = policy_kwargs
    if isinstance(kwargs.get("learning_rate"), str):
        kwargs["learning_rate"] = learning_rate(kwargs["learning_rate"])
    return kwargs


def learning_rate(spec: str) -> Any:
    """A learning rate given as text: a number (YAML reads ``1e-3`` as a string), or RL Zoo's
    ``lin_<value>``, falling linearly from ``value`` to 0 over the run, so that the last updates
    only fine-tune (the policies otherwise swing until the end)."""
    try:
        value = float(spec.removeprefix("lin_"))
    except ValueError:
        value = -1.0
    if value <= 0:
        raise ConfigError(
            f"learning_rate {spec!r}: give a positive number, or lin_<number> (like lin_1e-3) to decay it to 0"
        )
    return LinearSchedule(value, 0.0, 1.0) if spec.startswith("lin_") else value


def make_envs(config: dict[str, Any], n_envs: int | None = None, seed: int = 0):
    try:
        return make_vec_env(
            config["task"],
            config["n_agents"],
            n_envs=n_envs or config["n_envs"],
            seed=seed,
            **config["env_kwargs"],
        )
    except ValueError as error:
        raise ConfigError(str(error)) from error


def make_eval_envs(config: dict[str, Any], n_episodes: int, seed: int = EVAL_SEED):
    """Evaluation games (at most 50 played at once), seeded apart from the training games."""
    return make_envs(config, n_envs=min(n_episodes, 50), seed=seed)


def check_task_settings(config: dict[str, Any]) -> None:
    """The task's own check of the run's settings (pursuit: the shaping's discount is the learner's)."""
    try:
        task_spec(config["task"]).check(config)
    except ValueError as error:  # the hook's way of saying that the settings do not fit the task
        raise ConfigError(str(error)) from error


def task_config(config: dict[str, Any], n_agents: int) -> dict[str, Any]:
    """What a saved model records of its run: the task, team, env settings and algorithm."""
    return {"task": config["task"], "n_agents": n_agents, "env_kwargs": config["env_kwargs"], "algo": config["algo"]}
