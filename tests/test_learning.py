"""Learning improves the metric: a short seeded HGATSAC run beats a random team clearly."""

import numpy as np

from envs import make_vec_env
from sb3_hgat import HGATSAC
from sb3_hgat.evaluation import evaluate

EVAL_SEED, EVAL_EPISODES = 10_000, 40


def test_hgatsac_beats_random_on_two_agent_navigation():
    rng = np.random.default_rng(0)
    random_team = evaluate(
        lambda obs: rng.random((len(obs), 5), dtype=np.float32),
        make_vec_env("navigation", 2, n_envs=EVAL_EPISODES, seed=EVAL_SEED),
        EVAL_EPISODES,
    )
    model = HGATSAC(
        "MlpPolicy",
        make_vec_env("navigation", 2, n_envs=8, seed=0),
        seed=0,
        batch_size=256,
        policy_kwargs={"net_arch": [64, 64], "features_extractor_kwargs": {"embed_dim": 64, "n_heads": 2, "hops": 3}},
    ).learn(40_000)
    trained = evaluate(model, make_vec_env("navigation", 2, n_envs=EVAL_EPISODES, seed=EVAL_SEED), EVAL_EPISODES)
    # measured here: random -20.2 ± 6.3, trained -14.7 ± 4.2 (40 episodes, the same seeds); the margin
    # asked for is about three standard errors of the random team's mean
    assert trained.mean_return > random_team.mean_return + 3.0, (trained, random_team)
