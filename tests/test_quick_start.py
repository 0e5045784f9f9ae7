import json
import re
from pathlib import Path

import pytest

from benchmarks import quick_start
from benchmarks.stats import mean_std
from sb3_hgat.experiment import load_hyperparams, make_envs, new_model

SETTINGS = ("batch_size", "train_freq", "gradient_steps", "learning_rate", "gamma", "tau", "buffer_size")


def policy_settings(model) -> tuple:
    """The policy's constructor arguments, its HGAT's sizes resolved (a default given or not)."""
    params = model.policy._get_constructor_parameters()
    params.pop("lr_schedule"), params.pop("features_extractor_kwargs")
    hgat = model.policy.critic.features_extractor.hgat
    return params, (type(hgat), hgat.embed_dim, hgat.n_heads, hgat.hops, hgat.hierarchical, hgat.readout)


def test_the_readmes_recipe_snippet_builds_the_main_jobs_model():
    config = load_hyperparams(None)  # what `sb3-hgat train` runs
    cli = new_model(config, make_envs(config), verbose=0)
    snippet = quick_start.recipe_model(0, **quick_start.RECIPE_ENV)
    assert quick_start.SNIPPETS["recipe"][2] == config["timesteps"]
    assert quick_start.RECIPE_ENV == config["env_kwargs"]
    for name in (*SETTINGS, "learning_starts", "ent_coef", "target_entropy"):
        assert getattr(snippet, name) == getattr(cli, name), name
    assert policy_settings(snippet) == policy_settings(cli)
    shapes = {name: tensor.shape for name, tensor in snippet.policy.state_dict().items()}
    assert shapes == {name: tensor.shape for name, tensor in cli.policy.state_dict().items()}
    game = snippet.get_env().unwrapped.games[0]
    assert (game.action, game.success_bonus) == ("force", 10.0)


def test_a_seed_is_timed_evaluated_and_kept(tmp_path, monkeypatch):
    out = tmp_path / "quick_start.json"
    run = quick_start.run_seed("recipe", 0, timesteps=240, episodes=2)
    assert run["timesteps"] == 240 and run["n_episodes"] == 2 and run["minutes"] >= 0
    quick_start.record(out, "recipe", run)
    quick_start.record(out, "recipe", {**run, "seed": 1})
    held = json.loads(out.read_text())["recipe"]
    assert held["seeds"] == [0, 1]
    assert held["success_rate_percent"] == mean_std([run["success_rate"]] * 2, 100)

    def must_not_run(*args, **kwargs):
        raise AssertionError("a held seed ran again")

    monkeypatch.setattr(quick_start, "run_seed", must_not_run)
    quick_start.main(["--snippet", "recipe", "--seeds", "0", "1", "--out", str(out)])
    with pytest.raises(AssertionError, match="ran again"):
        quick_start.main(["--snippet", "recipe", "--seeds", "2", "--out", str(out)])


def test_the_readmes_quick_start_runs_and_is_the_benchmarked_snippet(tmp_path, monkeypatch):
    readme = (Path(__file__).parents[1] / "README.md").read_text()
    code = re.search(r"## Quick start\n\n```python\n(.*?)```", readme, re.S).group(1)
    assert "model.learn(450_000, progress_bar=True)" in code
    monkeypatch.chdir(tmp_path)  # it saves nav3.zip
    trained: dict = {}
    exec(
        code.replace("model.learn(450_000, progress_bar=True)", "trained['model'] = model.learn(300)"),
        {"trained": trained},
    )
    benchmarked = quick_start.recipe_model(0, **quick_start.RECIPE_ENV)
    assert policy_settings(trained["model"]) == policy_settings(benchmarked)
    for name in SETTINGS:
        assert getattr(trained["model"], name) == getattr(benchmarked, name), name
    assert (tmp_path / "nav3.zip").is_file()
