"""Recipes as data: the settings of a run, read from the YAML files under ``sb3_hgat/hyperparams/``
(RL Baselines3 Zoo's layout): ``defaults.yml`` (where every run starts), ``tasks.yml`` (each task's
recipe, the same for every method) and one file per algorithm, whose ``default`` section is its
keyword arguments and whose task sections are its own recipe on that task, at the task's own team
size. A run resolves defaults, then the algorithm's ``default``, then the task's recipe, then the
algorithm's own section for the task (unless ``shared``), then a settings file, then the command
line; every key is checked against ``defaults.yml``."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import yaml

HYPERPARAMS = Path(__file__).parent / "hyperparams"
SHARED_FILES = ("defaults", "tasks")


class ConfigError(ValueError):
    """Settings that cannot make a run (an unknown task or algorithm, a bad file): one clear line."""


def deep_update(base: dict, update: dict) -> dict:
    out = copy.deepcopy(base)
    for key, value in update.items():
        out[key] = deep_update(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
    return out


def read_settings(path: Path) -> dict[str, Any]:
    """A YAML file of settings, a mapping, or a clear error."""
    if not path.is_file():
        raise ConfigError(f"settings file {path} does not exist")
    data = yaml.safe_load(path.read_text()) or {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path} must hold a mapping of settings, got {type(data).__name__}")
    return data


def check_keys(settings: dict[str, Any], where: str, known: dict[str, Any] | None = None) -> None:
    """Refuse keys that are not run settings (``known``, by default ``defaults.yml``'s keys and
    ``algorithm``)."""
    known = DEFAULTS if known is None else known
    unknown = set(settings) - set(known)
    if unknown:
        raise ConfigError(f"{where} has unknown settings {sorted(unknown)}; known: {', '.join(known)}")


def algorithm_file(algo: str) -> dict[str, Any]:
    recipes = read_settings(HYPERPARAMS / f"{algo}.yml")
    if "default" not in recipes:
        raise ConfigError(
            f"{HYPERPARAMS / f'{algo}.yml'} needs a `default:` section (the algorithm's keyword arguments)"
        )
    return recipes


def task_defaults(
    task: str, algo: str = "hgatsac", shared: bool = False, n_agents: int | None = None, own_agents: int | None = None
) -> dict[str, Any]:
    """The settings of ``algo`` on ``task`` from the recipe files: the algorithm's own section for
    the task on top unless ``shared`` (the settings every method shares) or ``n_agents`` is another
    team size than the task's own (``own_agents``), at which it was not what learned."""
    if algo not in ALGORITHM_DEFAULTS:
        raise ConfigError(f"algo {algo!r} has no recipe file; known: {', '.join(ALGORITHM_DEFAULTS)}")
    base = {**DEFAULTS, "algo": algo, "algorithm": ALGORITHM_DEFAULTS[algo], "task": task}
    config = deep_update(base, {"n_agents": own_agents or DEFAULTS["n_agents"], **TASK_DEFAULTS.get(task, {})})
    own = OWN_RECIPES[algo].get(task, {})
    if own and not shared and n_agents in (None, own_agents):
        config = deep_update(config, own)
    return config


def load_recipes() -> tuple[dict, dict, dict, dict]:
    """Every shipped recipe file, keys checked: (defaults with the default algorithm's section,
    each algorithm's keyword arguments, each algorithm's own task sections, each task's recipe)."""
    defaults = read_settings(HYPERPARAMS / "defaults.yml")
    names = sorted(p.stem for p in HYPERPARAMS.glob("*.yml") if p.stem not in SHARED_FILES)
    files = {algo: algorithm_file(algo) for algo in sorted(names, key=lambda name: name != defaults["algo"])}
    algorithm_defaults = {algo: recipes.pop("default") for algo, recipes in files.items()}
    tasks = read_settings(HYPERPARAMS / "tasks.yml")
    known = {**defaults, "algorithm": algorithm_defaults[defaults["algo"]]}
    for where, sections in [("tasks", tasks), *files.items()]:
        for task, section in sections.items():
            check_keys(section, f"{HYPERPARAMS / where}.yml's {task!r}", known)
    return known, algorithm_defaults, files, tasks


DEFAULTS, ALGORITHM_DEFAULTS, OWN_RECIPES, TASK_DEFAULTS = load_recipes()
