"""Observation normalisation that keeps graph observations readable.

SB3's ``VecNormalize`` rescales every column of a flat observation, the entity masks included:
after a few hundred steps a mask entry is about 3e-4 instead of 0/1, and the attention, which
multiplies its weights by the mask, goes blind. :class:`GraphVecNormalize` normalises the
features as VecNormalize does and passes the mask columns through unchanged.
"""

from __future__ import annotations

import numpy as np
from stable_baselines3.common.running_mean_std import RunningMeanStd
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper, VecNormalize

from sb3_hgat.layout import layout_of


class GraphVecNormalize(VecNormalize):
    """SB3's ``VecNormalize`` over graph observations (a ``GraphBox``): features are normalised,
    masks stay 0/1. Takes VecNormalize's arguments; its rewards, saving and loading are SB3's."""

    def __init__(self, venv: VecEnv, *args, **kwargs) -> None:
        layout = layout_of(venv.observation_space)
        if layout is None:
            raise ValueError(
                f"GraphVecNormalize needs graph observations (a GraphBox), the env has {venv.observation_space}; "
                "use SB3's VecNormalize for plain observations"
            )
        self.mask_columns = layout.mask_columns()
        super().__init__(venv, *args, **kwargs)

    def _normalize_obs(self, obs: np.ndarray, obs_rms: RunningMeanStd) -> np.ndarray:
        normalized = super()._normalize_obs(obs, obs_rms)
        normalized[..., self.mask_columns] = obs[..., self.mask_columns]
        return normalized

    def _unnormalize_obs(self, obs: np.ndarray, obs_rms: RunningMeanStd) -> np.ndarray:
        unnormalized = super()._unnormalize_obs(obs, obs_rms)
        unnormalized[..., self.mask_columns] = obs[..., self.mask_columns]
        return unnormalized


def check_masks_survive(env: VecEnv) -> None:
    """Refuse an SB3 ``VecNormalize`` with ``norm_obs=True`` over graph observations, which would
    rescale the masks, with what to use instead."""
    wrapper: VecEnv = env
    while isinstance(wrapper, VecEnvWrapper):
        if (
            isinstance(wrapper, VecNormalize)
            and not isinstance(wrapper, GraphVecNormalize)
            and wrapper.norm_obs
            and layout_of(wrapper.observation_space) is not None
        ):
            raise ValueError(
                "VecNormalize(norm_obs=True) rescales the entity masks of graph observations with their features, "
                "which blinds the attention: wrap the env in sb3_hgat.GraphVecNormalize(env) instead (it leaves the "
                "masks alone), or pass VecNormalize(env, norm_obs=False) to normalise rewards only"
            )
        wrapper = wrapper.venv
