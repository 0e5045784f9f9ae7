"""Models of runs: a new one from settings, a saved one loaded onto its task (or another team
size), evaluated, or played for one episode."""

from __future__ import annotations

import copy
import inspect
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.save_util import load_from_zip_file
from stable_baselines3.common.vec_env import VecMonitor

from sb3_hgat.evaluation import evaluate
from sb3_hgat.recipes import (
    DEFAULTS,
    ConfigError,
)
from sb3_hgat.registry import make_env, task_spec
from sb3_hgat.settings import (
    EVAL_SEED,
    algorithm_class,
    algorithm_kwargs,
    check_task_settings,
    make_eval_envs,
    task_config,
)
from sb3_hgat.team import IncompatibleEnvError, TeamAlgorithm


def new_model(config: dict[str, Any], env: Any, tensorboard_log: str | None = None, verbose: int = 1):
    """A new model of the config's algorithm on ``env``, recording its task (``task_config``)."""
    check_task_settings(config)
    cls = algorithm_class(config["algo"])
    if not issubclass(cls, TeamAlgorithm):
        env = VecMonitor(env)  # SB3's SAC and PPO: one policy for every slot, episodes logged per slot
    kwargs = algorithm_kwargs(config)
    known = inspect.signature(cls).parameters
    takes_any = any(p.kind is inspect.Parameter.VAR_KEYWORD for p in known.values())
    unknown = [] if takes_any else sorted(set(kwargs) - set(known))
    if unknown:
        settings = sorted(name for name in known if name not in ("self", "policy", "env") and not name.startswith("_"))
        raise ConfigError(
            f"bad algorithm setting for {config['algo']}: {', '.join(unknown)} is not an argument of "
            f"{cls.__name__}; known: {', '.join(settings)}"
        )
    model = cls("MlpPolicy", env, seed=config["seed"], tensorboard_log=tensorboard_log, verbose=verbose, **kwargs)
    model.task_config = task_config(config, env.n_agents)  # type: ignore[attr-defined]  # SB3's SAC and PPO too
    return model


def load_model(path: str, env: Any = None, **settings: Any):
    """A model saved by any run (its class read from the file), on ``env`` if given, with
    ``settings`` (its class's keyword arguments, not its network's) in place of the saved ones."""
    file = Path(path)
    if not file.is_file() and not file.with_suffix(".zip").is_file():
        raise ConfigError(f"model file {path} does not exist")
    data, _, _ = load_from_zip_file(file, device="cpu", load_data=True)
    algo = ((data or {}).get("task_config") or {}).get("algo", "hgatsac")  # no data: load says so
    try:
        return algorithm_class(algo).load(file, env=env, device="cpu", **settings)
    except IncompatibleEnvError as error:
        raise ConfigError(str(error)) from error


def model_config(model: Any, task: str | None, n_agents: int | None) -> dict[str, Any]:
    """The task a saved model was trained on, with the caller's overrides."""
    saved = getattr(model, "task_config", None)
    if saved is None and task is None:
        raise ConfigError("this model does not record its task; pass --task")
    config = copy.deepcopy(DEFAULTS)
    config.update(saved or {})
    if task is not None:
        config["task"] = task
    if n_agents is not None:
        config["n_agents"] = n_agents
    return config


def load_for_task(path: str, task: str | None, n_agents: int | None, make_env: Any) -> tuple[Any, dict[str, Any]]:
    """A saved model on the task it records (or ``task`` / ``n_agents``), loaded with the env that
    ``make_env(config)`` builds for it: returns the model and the config."""
    config = model_config(load_model(path), task, n_agents)
    return load_model(path, env=make_env(config)), config


def evaluate_saved(
    path: str, n_episodes: int, task: str | None = None, n_agents: int | None = None, seed: int = EVAL_SEED
) -> tuple[Any, dict[str, Any]]:
    """A saved model on ``n_episodes`` games seeded from ``seed``, on the task it records (or
    ``task`` / ``n_agents``: another team size transfers): the Evaluation and the config."""
    model, config = load_for_task(path, task, n_agents, lambda config: make_eval_envs(config, n_episodes, seed))
    env = model.get_env()
    env.seed(seed)  # loading re-seeded the env with the model's training seed
    return evaluate(model, env, n_episodes), config


def play_episode(model: Any, config: dict[str, Any], seed: int, on_step=None) -> tuple[Any, int]:
    """One deterministic episode in a single game; ``on_step(env)`` after each step may return
    True to stop there. Returns the game (in its last state) and the number of steps."""
    env = make_env(config["task"], config["n_agents"], render_mode="rgb_array", **config["env_kwargs"])
    controlled = [a for a in env.possible_agents if task_spec(config["task"]).is_controlled()(a)]
    observations, _ = env.reset(seed=seed)
    steps = 0
    while env.agents:
        actions, _ = model.predict(np.stack([observations[a] for a in controlled]), deterministic=True)
        action_dict = dict(zip(controlled, actions))
        others = {a: observations[a] for a in env.possible_agents if a not in action_dict}
        if others:
            action_dict.update(env.default_opponent(env, others))
        observations, *_ = env.step(action_dict)
        steps += 1
        if on_step is not None and on_step(env):
            break
    return env, steps
