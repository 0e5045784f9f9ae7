"""Learning improves the metric: a short seeded HGATSAC run beats a random team clearly."""

from functools import partial

import numpy as np
import pytest

from sb3_hgat import HGATSAC
from sb3_hgat.envs import make_vec_env
from sb3_hgat.evaluation import evaluate

EVAL_SEED, EVAL_EPISODES = 10_000, 40


@pytest.mark.slow
def test_hgatsac_beats_random_on_two_agent_navigation():
    # the navigation recipe's force action and the main job's learning rate and discount
    # (sb3-hgat train's), without its success bonus so that both teams' returns are the same sum
    make = partial(make_vec_env, "navigation", 2, action="force")
    eval_env = make(n_envs=EVAL_EPISODES, seed=EVAL_SEED)
    rng = np.random.default_rng(0)
    low, high = eval_env.action_space.low, eval_env.action_space.high
    random_team = evaluate(
        lambda obs: rng.uniform(low, high, (len(obs), *low.shape)).astype(np.float32), eval_env, EVAL_EPISODES
    )
    model = HGATSAC(
        "MlpPolicy",
        make(n_envs=8, seed=0),
        seed=0,
        learning_rate=1e-3,
        gamma=0.95,
        batch_size=256,
        policy_kwargs={"net_arch": [64, 64], "features_extractor_kwargs": {"embed_dim": 64, "n_heads": 2, "hops": 3}},
    ).learn(40_000)
    trained = evaluate(model, make(n_envs=EVAL_EPISODES, seed=EVAL_SEED), EVAL_EPISODES)
    # measured here: random -21.2, trained -12.0 (seed 0; -12.5 with seed 1), 40 episodes, the same
    # games; the margin asked for is about three standard errors of the random team's mean. (With
    # MPE2's action, SAC's default rate and discount, the same 40 000 steps ended at -16.7 against
    # -20.2: so near the margin that float rounding decided it.)
    assert trained.mean_return > random_team.mean_return + 3.0, (trained, random_team)
