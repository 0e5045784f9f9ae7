"""Recipes are data: every shipped file loads, builds its model, and keeps the comparison fair."""

import pytest
import yaml

from sb3_hgat import recipes
from sb3_hgat.experiment import make_envs, new_model, task_defaults
from sb3_hgat.registry import TASKS

PAPER_TASKS = ("navigation", "line", "polygon", "pursuit")
SAC_BASED = ("hgatsac", "maac", "g2anet", "dgn", "sac")
SHARED_KEYS = ("learning_rate", "buffer_size", "learning_starts", "batch_size", "tau", "gamma", "train_freq")


def test_every_recipe_file_is_shipped_and_read():
    files = {path.stem for path in recipes.HYPERPARAMS.glob("*.yml")}
    assert files == {"defaults", "tasks", *recipes.ALGORITHM_DEFAULTS}
    assert set(recipes.TASK_DEFAULTS) <= set(TASKS)


@pytest.mark.parametrize("algo", sorted(recipes.ALGORITHM_DEFAULTS))
@pytest.mark.parametrize("task", PAPER_TASKS)
def test_every_shipped_recipe_builds_its_model(algo, task):
    config = task_defaults(task, algo)
    model = new_model(config, make_envs(config), verbose=0)
    assert type(model).__name__.lower() == algo or algo in ("sac", "ppo")


def test_the_sac_based_methods_share_the_sac_settings():
    shared = {key: recipes.ALGORITHM_DEFAULTS["sac"][key] for key in SHARED_KEYS}
    for algo in [*SAC_BASED, "maddpg"]:
        assert {key: recipes.ALGORITHM_DEFAULTS[algo][key] for key in SHARED_KEYS} == shared, algo


def test_an_algorithms_own_task_recipe_holds_at_the_tasks_team_size_only():
    own = recipes.OWN_RECIPES["hgatsac"]["line"]
    assert task_defaults("line", "hgatsac")["timesteps"] == own["timesteps"]
    assert task_defaults("line", "hgatsac", n_agents=10)["timesteps"] == recipes.TASK_DEFAULTS["line"]["timesteps"]
    assert task_defaults("line", "hgatsac", shared=True)["algorithm"]["train_freq"] == 1


def test_a_recipe_file_with_an_unknown_setting_is_refused_with_its_name(tmp_path, monkeypatch):
    for path in recipes.HYPERPARAMS.glob("*.yml"):
        (tmp_path / path.name).write_text(path.read_text())
    (tmp_path / "maac.yml").write_text(yaml.safe_dump({"default": {}, "line": {"timestep": 5}}))
    monkeypatch.setattr(recipes, "HYPERPARAMS", tmp_path)
    with pytest.raises(recipes.ConfigError, match=r"maac.yml's 'line' has unknown settings \['timestep'\]"):
        recipes.load_recipes()
