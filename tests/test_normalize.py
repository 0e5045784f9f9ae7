"""Graph observations survive observation normalisation: masks stay 0/1."""

import numpy as np
import pytest
from stable_baselines3.common.vec_env import VecNormalize

from sb3_hgat import HGATSAC, GraphVecNormalize
from sb3_hgat.envs import make_vec_env
from sb3_hgat.layout import layout_of

TINY = {"net_arch": [16], "features_extractor_kwargs": {"embed_dim": 8, "n_heads": 2, "hops": 1}}


def step_randomly(env, steps: int) -> np.ndarray:
    env.reset()
    for _ in range(steps):
        obs, *_ = env.step(np.stack([env.action_space.sample() for _ in range(env.num_envs)]))
    return obs


def test_graph_vec_normalize_keeps_masks_and_normalises_features():
    raw = make_vec_env("navigation", 3, n_envs=2, seed=0)
    layout = layout_of(raw.observation_space)
    masks = layout.mask_columns()
    env = GraphVecNormalize(raw)
    obs = step_randomly(env, 400)
    assert set(np.unique(obs[:, masks])) <= {0.0, 1.0} and obs[:, masks].any()
    features = np.setdiff1d(np.arange(obs.shape[1]), masks)
    unnormalised = env.get_original_obs()
    assert not np.allclose(obs[:, features], unnormalised[:, features])  # the features are normalised
    np.testing.assert_array_equal(env.unnormalize_obs(obs)[:, masks], obs[:, masks])


def test_sb3s_vec_normalize_over_graph_observations_is_refused_with_what_to_use():
    env = VecNormalize(make_vec_env("navigation", 3, n_envs=2, seed=0))
    with pytest.raises(ValueError, match="rescales the entity masks.*GraphVecNormalize.*norm_obs=False"):
        HGATSAC("MlpPolicy", env, policy_kwargs=TINY)
    rewards_only = VecNormalize(make_vec_env("navigation", 3, n_envs=2, seed=0), norm_obs=False)
    HGATSAC("MlpPolicy", rewards_only, policy_kwargs=TINY, learning_starts=50, batch_size=24).learn(200)


def test_hgatsac_trains_on_graph_vec_normalize():
    env = GraphVecNormalize(make_vec_env("navigation", 3, n_envs=2, seed=0))
    model = HGATSAC("MlpPolicy", env, policy_kwargs=TINY, learning_starts=50, batch_size=24).learn(300)
    assert np.isfinite(model.logger.name_to_value["train/critic_loss"])
    batch = model.replay_buffer.sample(24, env=model.get_vec_normalize_env())  # what the update reads
    masks = batch.observations.flatten(0, 1)[:, layout_of(env.observation_space).mask_columns()]
    assert set(masks.unique().tolist()) <= {0.0, 1.0} and masks.any()
