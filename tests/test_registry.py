"""Tasks by name: the paper's four, and one a user registers without editing sb3-hgat."""

from pathlib import Path

import numpy as np
import pytest

from sb3_hgat import HGATSAC, make_vec_env, register
from sb3_hgat.evaluation import evaluate
from sb3_hgat.registry import TASKS, task_spec

EXAMPLES = Path(__file__).parents[1] / "docs" / "examples"
TINY = {"net_arch": [32], "features_extractor_kwargs": {"embed_dim": 16, "n_heads": 2, "hops": 1}}
TINY["actor_averaging"] = 0.05  # the averaged actor follows within the few hundred updates


@pytest.fixture
def rendezvous(monkeypatch):
    monkeypatch.syspath_prepend(str(EXAMPLES))
    monkeypatch.setitem(TASKS, "rendezvous", task_spec("navigation"))  # restored after the test
    return register("rendezvous", "rendezvous:Rendezvous", default_agents=3, min_agents=2)


def test_the_papers_tasks_are_registered_with_their_team_sizes():
    paper = {"navigation": 3, "line": 5, "polygon": 4, "pursuit": 4}
    assert {name: TASKS[name].default_agents for name in paper} == paper
    pursuit = make_vec_env("pursuit", 4, n_envs=1)
    assert pursuit.n_agents == 4  # the prey are the opponent's, not slots


@pytest.mark.slow
def test_a_registered_task_of_ones_own_trains_evaluates_and_transfers(rendezvous, tmp_path):
    env = make_vec_env("rendezvous", n_agents=3, n_envs=4, seed=0)
    model = HGATSAC("MlpPolicy", env, policy_kwargs=TINY, learning_starts=300, batch_size=96, gamma=0.9, seed=0)
    before = evaluate(model, make_vec_env("rendezvous", 3, n_envs=4, seed=10_000), 32).mean_return
    model.learn(9_000)
    after = evaluate(model, make_vec_env("rendezvous", 3, n_envs=4, seed=10_000), 32).mean_return
    assert after > before  # it learns to gather
    model.save(tmp_path / "rendezvous3")
    bigger = make_vec_env("rendezvous", n_agents=5, n_envs=2, seed=0)
    moved = HGATSAC.load(tmp_path / "rendezvous3", env=bigger)  # the same weights on more agents
    assert moved.predict(bigger.reset(), deterministic=True)[0].shape == (10, 2)


def test_a_registered_task_replays_the_same_games_from_the_same_seeds(rendezvous):
    """Past the first reset too: the VecEnv resets a finished game without a seed, so an env that
    drew fresh entropy there (as the example once did) made every seeded run of it unrepeatable."""
    model = HGATSAC("MlpPolicy", make_vec_env("rendezvous", 3, n_envs=2, seed=0), policy_kwargs=TINY, seed=0)
    first, again = (evaluate(model, make_vec_env("rendezvous", 3, n_envs=2, seed=10_000), 6) for _ in range(2))
    assert (first.mean_return, first.return_std) == (again.mean_return, again.return_std)


def test_bad_registrations_and_names_say_what_to_do(rendezvous):
    with pytest.raises(ValueError, match="task 'rendezvus' is unknown; known tasks: navigation, .*rendezvous"):
        make_vec_env("rendezvus")
    with pytest.raises(ValueError, match="n_agents=1 is out of range for task 'rendezvous': it takes 2 to 20"):
        make_vec_env("rendezvous", n_agents=1)
    with pytest.raises(ValueError, match="must be 'module:attribute'"):
        register("broken", "rendezvous.Rendezvous", default_agents=3).make_env()
    with pytest.raises(ValueError, match="default_agents=1 must lie in"):
        register("too_small", "rendezvous:Rendezvous", default_agents=1, min_agents=2)
    assert np.isfinite(make_vec_env("rendezvous", n_envs=1).reset()).all()
